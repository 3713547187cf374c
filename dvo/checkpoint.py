"""Checkpoint files on disk: atomic writes, and weights-only reads of files we did not write."""

from __future__ import annotations

import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from dvo.atomic import open_atomic
from dvo.errors import ConfigError


def atomic_torch_save(obj: Any, path: str | Path) -> None:
    """`torch.save` through `dvo.atomic.open_atomic`: a process killed at any moment, or a full disk, leaves the
    previous file or the new one, never a truncated one; a failed write is a one-line `WriteError`."""
    with open_atomic(path, "wb") as f:
        torch.save(obj, f)


class CheckpointError(ConfigError):
    """A checkpoint file given as an option is missing or unreadable."""


ZIP_MAGIC = b"PK\x03\x04"  # the start of a file `torch.save` writes (a zip archive)
PICKLE_MAGIC = b"\x80"  # the start of a pickle (protocol 2 and later), as the legacy `torch.save` format
RUN_CHECKPOINT_KEYS = ("state_dict", "global_step", "pytorch-lightning_version")  # of every `dvo fit` checkpoint
WEIGHTS_FORMAT = "dvo-weights"  # the `format` of a self-contained weights file (`dvo weights pack`, dvo.weights)
WEIGHTS_VERSION = 1  # the newest layout of a weights file this code reads
# the entries of a weights file: `format`, `version`, the network's `state_dict`, the run `config` it rebuilds from,
# its `camera` (`dvo.data.camera.Camera.to_dict`, or None) and `provenance` (global_step, dvo_version, created)
WEIGHTS_KEYS = ("format", "version", "state_dict", "config", "camera", "provenance")


def _damage(path: Path, head: bytes) -> str | None:
    """Why `path`, starting with `head`, cannot be a complete `torch.save` file, judged without loading it."""
    size = path.stat().st_size
    if size == 0:
        return "empty file (0 bytes)"
    if head == ZIP_MAGIC and not zipfile.is_zipfile(path):
        return f"truncated ({size} bytes; the end of its zip archive is missing)"
    return None


def _reason(err: Exception, head: bytes) -> str:
    """What a failed `torch.load` of a file starting with `head` says, in a few words on one line."""
    if not head.startswith((ZIP_MAGIC, PICKLE_MAGIC)):
        return "not a PyTorch file (neither a zip archive nor a pickle)"
    if isinstance(err, pickle.UnpicklingError):
        return "it holds Python objects besides tensors, which weights-only loading refuses (it could run code)"
    first = str(err).strip().split(". ")[0].splitlines()
    return f"damaged ({first[0] if first else type(err).__name__})"


def _torch_load(path: Path, what: str) -> Any:
    """`torch.load(path, weights_only=True)` (no code is executed); errors start with `<path>: <what>: `."""
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    with path.open("rb") as f:
        head = f.read(len(ZIP_MAGIC))
    if problem := _damage(path, head):
        raise CheckpointError(f"{path}: {what}: {problem}")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for corrupt or pickled-code files
        raise CheckpointError(f"{path}: {what}: {_reason(err, head)}") from err


def load_foreign_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint file of unknown origin with `weights_only=True` (no code is executed).

    Raises:
        CheckpointError: the file is missing, empty, truncated, or not a tensors-only checkpoint.
    """
    return _torch_load(Path(path), "not a readable weights-only checkpoint")


def load_run_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint of `dvo fit` (a Lightning checkpoint) with `weights_only=True`.

    Raises:
        CheckpointError: the file is missing, empty, truncated, damaged, or not a Lightning checkpoint
            (`RUN_CHECKPOINT_KEYS` missing); the message names the file and says which.
    """
    path = Path(path)
    checkpoint = _torch_load(path, "not a dvo checkpoint")
    if missing := [k for k in RUN_CHECKPOINT_KEYS if not isinstance(checkpoint, dict) or k not in checkpoint]:
        raise CheckpointError(f"{path}: not a dvo checkpoint: no {', '.join(missing)} (`dvo fit` writes them)")
    return checkpoint


def is_weights_file(checkpoint: Any, path: str | Path) -> bool:
    """Whether a loaded `checkpoint` is a weights file (`WEIGHTS_FORMAT`) rather than a checkpoint of `dvo fit`.

    Raises:
        CheckpointError: it says it is one but lacks entries of `WEIGHTS_KEYS`, or a newer dvo wrote it.
    """
    if not (isinstance(checkpoint, dict) and checkpoint.get("format") == WEIGHTS_FORMAT):
        return False
    if missing := [k for k in WEIGHTS_KEYS if k not in checkpoint]:
        raise CheckpointError(f"{path}: incomplete weights file: no {', '.join(missing)} "
                              "(`dvo weights pack` writes them)")
    if not isinstance(checkpoint["version"], int) or checkpoint["version"] > WEIGHTS_VERSION:
        raise CheckpointError(f"{path}: weights file of version {checkpoint['version']}, this dvo reads up to "
                              f"{WEIGHTS_VERSION} (upgrade dvo)")
    return True


@dataclass
class StateDifferences:
    """How a checkpoint's tensors differ from a module's state dict (key order of each side kept).

    Attributes:
        missing: keys of the module the checkpoint lacks.
        unexpected: keys of the checkpoint the module lacks.
        mismatched: (key, checkpoint shape, module shape) of the keys both have with other shapes.
    """

    missing: list[str]
    unexpected: list[str]
    mismatched: list[tuple[str, tuple[int, ...], tuple[int, ...]]]


def state_differences(own: dict[str, torch.Tensor], state: dict[str, torch.Tensor]) -> StateDifferences:
    """Compare a checkpoint's `state` with a module's `own` state dict."""
    return StateDifferences(
        missing=[k for k in own if k not in state],
        unexpected=[k for k in state if k not in own],
        mismatched=[(k, tuple(state[k].shape), tuple(v.shape)) for k, v in own.items()
                    if k in state and state[k].shape != v.shape],
    )


NETWORK_PREFIX = "network."  # the VO module's network in a Lightning checkpoint's state dict


def resolve_checkpoint(path: str | Path) -> Path:
    """A checkpoint file, or a run directory standing for its `checkpoints/last.ckpt`."""
    path = Path(path)
    return path / "checkpoints" / "last.ckpt" if path.is_dir() else path


def load_network_weights(network: torch.nn.Module, path: str | Path) -> list[str]:
    """Initialise `network` from the network of another run's checkpoint (`init_from`), in place.

    Unlike resuming, only the weights (and buffers, such as the target statistics) are taken: the
    optimiser, the step count and the schedule start afresh. Tensors the checkpoint lacks keep their
    initialisation (for example Refining's, when a `full` network starts from a `tracking` one).

    Args:
        network: the network to initialise.
        path: a Lightning checkpoint of `dvo fit` (`network.*` keys) or its run directory.

    Returns:
        the names of the tensors loaded.

    Raises:
        CheckpointError: the file is missing or unreadable, holds no network, has tensors the network does
            not have, or tensors of other shapes; the message names each of them.
    """
    path = resolve_checkpoint(path)
    state = load_foreign_checkpoint(path)
    weights = {k.removeprefix(NETWORK_PREFIX): v for k, v in state.get("state_dict", {}).items()
               if k.startswith(NETWORK_PREFIX)}
    if not weights:
        raise CheckpointError(f"{path}: no network weights (`network.*` keys of a `dvo fit` checkpoint)")
    differences = state_differences(network.state_dict(), weights)
    unexpected = sorted(differences.unexpected)
    mismatched = [f"{k} {saved} in the checkpoint, {current} in the network"
                  for k, saved, current in differences.mismatched]
    if unexpected or mismatched:
        parts = [f"{path}: the checkpoint's network does not fit this one (check width, mode, batch_norm)"]
        if unexpected:
            parts.append(f"tensors the network lacks: {', '.join(unexpected)}")
        if mismatched:
            parts.append(f"tensors of another shape: {'; '.join(mismatched)}")
        raise CheckpointError("; ".join(parts))
    network.load_state_dict(weights, strict=False)
    return sorted(weights)
