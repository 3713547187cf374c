"""Files written whole or not at all, and the one line that says why a write failed.

Every file dvo writes goes through `replacing` (a temporary path beside the target, for writers that take a
file name: matplotlib, torch.export, ONNX, numpy) or `open_atomic` (a file object): the body writes the
temporary file, which is fsynced and renamed over the target when the body returns and removed when it raises,
so a killed process or a full disk leaves the previous file or the new one, never a partial one. A temporary file
is named with its writer's host and process id; the next write of the same target removes those whose process
no longer runs (a writer killed with SIGKILL cannot remove its own).

A full disk, a read-only file system or a refused permission (the `OSError` raised, or found in the chain of
the exception raised: torch's zip writer wraps it in a RuntimeError) becomes a `WriteError`, one line and exit
status 2: `cannot write PATH: no space left on device (N MiB free)` / `read-only file system` /
`permission denied`. `write_error` gives the CLI's boundary that line for a write made elsewhere (a library's).
"""

from __future__ import annotations

import errno
import glob
import os
import re
import secrets
import shutil
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from dvo.errors import WriteError

REASONS = {  # errno of a failed write -> the reason `WriteError` gives
    errno.ENOSPC: "no space left on device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EROFS: "read-only file system",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
}
_FULL = (errno.ENOSPC, errno.EDQUOT)  # reasons that say how much space is left
MIB = 2**20
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL
_MODE = 0o666  # before the umask, as `open(path, "w")` creates files


def _free_mib(path: Path) -> int:
    """Free MiB on the file system of `path` (of its nearest existing folder)."""
    folder = next((p for p in (path, *path.parents) if p.exists()), Path.cwd())
    return shutil.disk_usage(folder).free // MIB


def _os_error(err: BaseException) -> OSError | None:
    """The first `OSError` of `REASONS` in the chain of `err` (its causes and contexts), if any."""
    seen: set[int] = set()
    current: BaseException | None = err
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        if isinstance(current, OSError) and current.errno in REASONS:
            return current
        current = current.__cause__ or current.__context__
    return None


def write_error(err: BaseException, path: str | Path | None = None) -> WriteError | None:
    """The `WriteError` of `err` when a full disk, a read-only file system or a permission caused it, naming
    `path` (default: the file the `OSError` names); None when something else did."""
    cause = _os_error(err)
    if cause is None or cause.errno is None:  # (an errno of REASONS: never None)
        return None
    named = path if path is not None else cause.filename
    target = Path(os.fsdecode(named)) if named is not None else None
    reason = REASONS[cause.errno]
    if cause.errno in _FULL and target is not None:
        reason += f" ({_free_mib(target)} MiB free)"
    return WriteError(target, reason)


@contextmanager
def write_errors(path: str | Path) -> Iterator[None]:
    """Turns a failed write of `path` in the body into its `WriteError` (other exceptions pass)."""
    try:
        yield
    except WriteError:
        raise
    except Exception as err:
        if (error := write_error(err, path)) is None:
            raise
        raise error from None


def check_folder(folder: str | Path, target: str | Path | None = None) -> Path:
    """`folder`, once no existing part of it is a file; else a `WriteError` naming `target` (default: the folder)
    says which part is (`--out` names a file)."""
    folder = Path(folder)
    existing = next((p for p in (folder, *folder.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise WriteError(folder if target is None else target, f"{existing} is a file, not a folder")
    return folder


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _running(pid: int) -> bool:
    """Whether process `pid` runs on this host (a process of another user counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale(path: Path, prefix: str) -> None:
    """Removes the temporary files of `path` (`.STEM.tmp-HOST-PID-HEX.SUFFIX`, `prefix` the part up to HOST-)
    whose writer on this host no longer runs: it was killed before it could remove them."""
    name = re.compile(rf"{re.escape(prefix)}(\d+)-[0-9a-f]{{8}}{re.escape(path.suffix)}")
    for tmp in path.parent.glob(f"{glob.escape(prefix)}*{glob.escape(path.suffix)}"):
        if (found := name.fullmatch(tmp.name)) and not _running(int(found[1])):
            tmp.unlink(missing_ok=True)


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A new temporary file beside `path`, with its suffix (`.02.tmp-node1-4242-1f2e3d4c.txt`: host, process id),
    for the body to write by name; fsynced and renamed over `path` when the body returns, removed when it raises.
    Parents are created; the temporary files of killed writers of `path` removed; a failed write is a
    `WriteError`."""
    path = Path(path)
    with write_errors(path):
        check_folder(path.parent, path).mkdir(parents=True, exist_ok=True)
        prefix = f".{path.stem}.tmp-{socket.gethostname()}-"
        _remove_stale(path, prefix)
        tmp = path.with_name(f"{prefix}{os.getpid()}-{secrets.token_hex(4)}{path.suffix}")
        os.close(os.open(tmp, _CREATE, _MODE))
        try:
            yield tmp
            _fsync(tmp)
            os.replace(tmp, path)
            _fsync(path.parent)
        finally:
            tmp.unlink(missing_ok=True)


@contextmanager
def open_atomic(path: str | Path, mode: str = "w", newline: str | None = None) -> Iterator[IO[Any]]:
    """`open(path, mode)` through `replacing`: the file appears at `path` whole, once the body returns."""
    with replacing(path) as tmp, open(tmp, mode, newline=newline) as f:
        yield f


def write_text(path: str | Path, text: str) -> Path:
    """`text` as the file `path`, atomically; returns the path."""
    with open_atomic(path) as f:
        f.write(text)
    return Path(path)

