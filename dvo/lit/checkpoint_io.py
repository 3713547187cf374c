"""Checkpoint files: atomic saves, and safe loading of checkpoints we did not write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

from dvo.errors import DataError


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


class AtomicCheckpointIO(TorchCheckpointIO):
    """Lightning checkpoint IO whose saves are atomic (see `atomic_torch_save`)."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path: str | Path, storage_options: Any = None) -> None:
        atomic_torch_save(checkpoint, path)


def load_foreign_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint file of unknown origin with `weights_only=True` (no code is executed).

    Raises:
        DataError: the file is missing or is not a tensors-only checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: checkpoint file not found")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for corrupt or pickled-code files
        raise DataError(f"{path}: not a readable weights-only checkpoint ({err})") from err
