"""Exceptions for mistakes a user can make: each message names the file and line or frame."""

from __future__ import annotations

from pathlib import Path


class DvoError(Exception):
    """Base class of every error caused by user input (files, options); `dvo` exits with `status`."""

    status = 2


class FormatError(DvoError):
    """A file does not follow its format.

    Args:
        path: the file.
        message: what is wrong.
        line: 1-based line number, when the problem sits on one line.
    """

    def __init__(self, path: str | Path, message: str, line: int | None = None) -> None:
        self.path = Path(path)
        self.line = line
        where = f"{self.path}:{line}" if line is not None else f"{self.path}"
        super().__init__(f"{where}: {message}")


class DataError(DvoError):
    """A dataset on disk is incomplete or inconsistent (missing frames, counts that differ, ...)."""


class ConfigError(DvoError):
    """An option or a combination of options is invalid."""


class UsageError(ConfigError):
    """Options that do not go together; `dvo` prints the command's usage line before the message."""


class RunInUseError(DvoError):
    """Another process holds the run directory (`dvo.lit.lock`); `dvo` exits with `status`, so that a sweep can
    tell a cell that runs elsewhere from one that failed."""

    status = 75  # EX_TEMPFAIL of sysexits.h: try again later


class WriteError(DvoError):
    """A file cannot be written: a full disk, a read-only file system, a refused permission (`dvo.atomic`).

    Args:
        path: the file, None when the failed write did not name it.
        reason: why, `no space left on device (12 MiB free)`.
    """

    def __init__(self, path: str | Path | None, reason: str) -> None:
        self.path = None if path is None else Path(path)
        super().__init__(f"cannot write{'' if path is None else f' {path}'}: {reason}")


def dvo_cause(err: BaseException) -> DvoError | None:
    """The `DvoError` that `err` is or that caused it (`raise ... from`: a library that wraps a user's mistake in
    its own exception, as jsonargparse does when a model refuses its options), None when there is none."""
    seen: set[int] = set()
    found: BaseException | None = err
    while found is not None and id(found) not in seen:
        if isinstance(found, DvoError):
            return found
        seen.add(id(found))
        found = found.__cause__
    return None
