"""Self-contained weights files: a trained network in one file that needs no run folder (`dvo weights pack`).

A weights file (`dvo.checkpoint.WEIGHTS_KEYS`) holds the network's `state_dict` (floating tensors as float32,
without the optimiser's state, the callbacks or the loops of a `dvo fit` checkpoint), the run configuration it
rebuilds from as a plain dict (`dvo.inference.run_config`, without the files its training started from), the
camera of the frames it trained on (`dvo.inference.trained_camera`, or None) and its provenance. Everything in
it is a dict, list, str, number, None or tensor, so it loads with `torch.load(weights_only=True)`;
`dvo.inference.load_network` (`dvo predict-seq --ckpt`, `dvo export --ckpt`) reads it as it reads a checkpoint.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import torch

import dvo
from dvo.checkpoint import WEIGHTS_FORMAT, WEIGHTS_VERSION, atomic_torch_save, load_run_checkpoint, resolve_checkpoint
from dvo.data.cache import file_sha256
from dvo.inference import load_network, without_initial_weights


@dataclass(frozen=True)
class PackedWeights:
    """A weights file written: its `path`, `size` in bytes and `sha256` (hex)."""

    path: Path
    size: int
    sha256: str


def _compact(tensor: torch.Tensor) -> torch.Tensor:
    """A tensor on its own storage (a view would carry its whole base), floating point as float32."""
    tensor = tensor.detach().cpu()
    return (tensor.float() if tensor.is_floating_point() else tensor).clone()


def pack_weights(ckpt: Path, out: Path, config: Path | None = None) -> PackedWeights:
    """Write the weights file of a checkpoint of `dvo fit` to `out` (atomically: a killed process leaves no half
    file), after checking that the network rebuilds from it.

    Args:
        ckpt: a checkpoint of `dvo fit` (`last.ckpt`, `best.ckpt`), or its run folder (its `last.ckpt`).
        out: the weights file to write.
        config: its run configuration (default: `config.yaml` of the run folder).

    Raises:
        CheckpointError: `ckpt` is not a readable checkpoint of `dvo fit`.
        DataError: the run configuration is missing, or the weights do not fit its network.
    """
    ckpt = resolve_checkpoint(ckpt)
    checkpoint = load_run_checkpoint(ckpt)
    network = load_network(ckpt, config)  # the network rebuilds from it: so will it from the file
    weights: dict[str, Any] = {
        "format": WEIGHTS_FORMAT,
        "version": WEIGHTS_VERSION,
        "state_dict": {k: _compact(v) for k, v in checkpoint["state_dict"].items()},
        "config": without_initial_weights(network.config),
        "camera": None if network.camera is None else network.camera.to_dict(),
        "provenance": {"global_step": int(checkpoint["global_step"]), "dvo_version": dvo.__version__,
                       "created": datetime.now(UTC).isoformat(timespec="seconds"), "source": str(ckpt)},
    }
    atomic_torch_save(weights, out)
    return PackedWeights(out, out.stat().st_size, file_sha256(out))
