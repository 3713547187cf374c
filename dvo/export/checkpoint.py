"""A checkpoint of `dvo fit` exported as its streaming network's window step (`dvo export`).

The network is rebuilt as `dvo predict-seq` rebuilds it (`dvo.inference.load_module`) and exported as its
window step (`dvo.export.program`): T uint8 frames in, their T poses relative to the first out, in metres,
with the target statistics, the memory thresholds and a `dvo.json` record (format version, image size,
window, mode) inside. `dvo.export.run_exported` chains the windows into `dvo predict-seq`'s poses.
`check_export` runs a written file on one window of random frames against the eager network.
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

import numpy as np
import torch

import dvo
from dvo.checkpoint import resolve_checkpoint
from dvo.errors import ConfigError
from dvo.export.metadata import FORMAT_VERSION, ExportMetadata
from dvo.export.program import ExportFormat, WindowStep, write_program
from dvo.export.runtime import load_exported
from dvo.inference import load_run, trained_size
from dvo.lit.vo_module import VOModule
from dvo.model.network import choice

CHECK_SEED = 0  # of the random frames of the check after writing


def export_thresholds(module: VOModule, dataset: str | None) -> tuple[float, float]:
    """(theta_rot, theta_trans) of the memory selection on `dataset`'s sequences, as `dvo predict-seq` takes
    them; a run with thresholds per dataset (`memory_thresholds`) must name the dataset."""
    if dataset is None and module.memory_thresholds:
        names = ", ".join(sorted(module.memory_thresholds))
        raise ConfigError(f"the run has memory thresholds per dataset ({names}): pass --dataset")
    if dataset is None:
        return module.network.theta_rot, module.network.theta_trans
    return module.thresholds(dataset)


def export_checkpoint(ckpt: str | Path, fmt: ExportFormat | str, out: str | Path, config: Path | None = None,
                      size: tuple[int, int] | None = None, seq_len: int | None = None,
                      dataset: str | None = None) -> tuple[Path, ExportMetadata, WindowStep]:
    """Export a checkpoint of `dvo fit` (or its run directory).

    Args:
        ckpt: the checkpoint, or a run directory (its `checkpoints/last.ckpt`).
        fmt: "torch-export" (a .pt2 file) or "onnx" (a .onnx file).
        out: the file to write; its suffix must be the format's.
        config: the run configuration (default: `config.yaml` of the run).
        size: (H, W) of the frames (default: the run's training size).
        seq_len: window length T (default: the module's `eval_seq_len`).
        dataset: the dataset whose memory thresholds to bake in (default: the network's own).

    Returns:
        the file written, its metadata and the eager step it was exported from.
    """
    fmt, out, ckpt = choice(ExportFormat, fmt, "--format"), Path(out), resolve_checkpoint(ckpt)
    if out.suffix != fmt.suffix:
        raise ConfigError(f"--out {out}: a {fmt.value} program is written to a {fmt.suffix} file")
    if out.is_dir():
        raise ConfigError(f"--out {out} is a folder; name the file to write")
    if seq_len is not None and seq_len < 2:
        raise ConfigError(f"--seq-len must be at least 2 (a window of one pair), got {seq_len}")
    module, raw = load_run(ckpt, config)
    size = size or trained_size(raw)
    if size is None:
        raise ConfigError(f"{ckpt}: the run does not record its image size (data.init_args.image_size): pass --size")
    step = WindowStep(module.network, export_thresholds(module, dataset))
    window = seq_len or module.eval_seq_len
    metadata = ExportMetadata(format_version=FORMAT_VERSION, image_size=cast("tuple[int, int]", tuple(size)),
                              window=window, stride=window - 1, mode=module.network.mode.value,
                              thresholds=step.thresholds, source=str(ckpt), dvo_version=dvo.__version__)
    return write_program(step, metadata, out, fmt), metadata, step


def check_export(path: Path, step: WindowStep, seed: int = CHECK_SEED) -> float:
    """Largest absolute difference between the file's and the eager step's poses on a window of random frames."""
    program = load_exported(path)
    frames = np.random.default_rng(seed).integers(0, 256, program.metadata.input_shape, dtype=np.uint8)
    with torch.no_grad():
        eager = step(torch.from_numpy(frames)).numpy()
    return float(np.abs(program(frames) - eager).max())
