"""Checkpoint files on disk: atomic writes, and weights-only reads of files we did not write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from dvo.errors import ConfigError


def atomic_torch_save(obj: Any, path: str | Path) -> None:
    """`torch.save` to a temporary file in the same folder, fsync, then `os.replace`.

    A process killed at any moment leaves either the previous file or the new one, never a
    truncated one: `os.replace` is atomic on POSIX file systems.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class CheckpointError(ConfigError):
    """A checkpoint file given as an option is missing or unreadable."""


def load_foreign_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint file of unknown origin with `weights_only=True` (no code is executed).

    Raises:
        CheckpointError: the file is missing or is not a tensors-only checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for corrupt or pickled-code files
        raise CheckpointError(f"{path}: not a readable weights-only checkpoint ({err})") from err
