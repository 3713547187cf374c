"""A checkpoint of `dvo fit` exported as its streaming network's window step (`dvo export`).

The network is rebuilt as `dvo predict-seq` rebuilds it (`dvo.inference.load_module`) and exported as its
window step (`dvo.export.program`): T uint8 frames in, their T poses relative to the first out, in metres,
with the target statistics, the memory thresholds and a `dvo.json` record (format version, image size,
window, mode, precision, the network's camera) inside. `dvo.export.run_exported` chains the windows into
`dvo predict-seq`'s poses. `--precision` (`dvo.export.precision`) picks float32, bfloat16 (torch.export) or int8
(ONNX, calibrated on windows of the run's training split: `split_readers`, `dvo.export.quantize`).
`check_export` runs a written file on one window of random frames against the eager float32 network.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import lightning as L
import numpy as np
import torch

import dvo
from dvo.checkpoint import resolve_checkpoint
from dvo.data.modules.base import SequenceDataModule
from dvo.data.modules.synthetic import SyntheticDataModule
from dvo.data.sequence import SequenceReader
from dvo.errors import ConfigError
from dvo.export.metadata import FORMAT_VERSION, ExportMetadata
from dvo.export.precision import Precision, check_precision
from dvo.export.program import ExportFormat, WindowStep, write_program
from dvo.export.quantize import (
    CALIBRATION_METHOD,
    CALIBRATION_WINDOWS,
    INT8_FLOAT_LAYERS,
    CalibrationWindows,
    calibration_method,
    float_nodes,
    step_convolutions,
    write_int8,
)
from dvo.export.runtime import load_exported
from dvo.inference import LoadedNetwork, instantiate, load_network, trained_size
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


def _run_data(raw: dict[str, Any], split: str, root: Path | None) -> SequenceDataModule:
    """The run's DataModule (its configuration `raw`, without the frame cache), `root` replacing its data root.

    Rendered data (`SyntheticDataModule`) is read where it is, never rendered here: `root` may be the folder
    that holds the rendered dataset (the configuration's `root`) or that dataset's own folder.

    Raises:
        ConfigError: `root` is not a folder; the rendered dataset is not under the data root.
    """
    settings = raw["data"].setdefault("init_args", {})
    settings["cache_dir"] = None  # decode the frames read rather than build the cache of every frame
    if root is not None:
        if not root.is_dir():
            raise ConfigError(f"--data-root {root}: no such folder")
        settings["root"] = str(root)
    data = cast("SequenceDataModule", instantiate(raw, "data", L.LightningDataModule))
    if isinstance(data, SyntheticDataModule) and not data.folder.is_dir():
        if root is not None and root.name == data.folder.name:  # the dataset's own folder
            settings["root"] = str(root.parent)
            return _run_data(raw, split, None)
        raise ConfigError(f"the run's {split} split, the rendered dataset {data.folder.name}, is not in "
                          f"{data.folder.parent}: pass --data-root, the folder that holds it")
    return data


def split_readers(network: LoadedNetwork, split: str, size: tuple[int, int] | None = None,
                  root: str | Path | None = None) -> tuple[list[SequenceReader], dict[str, Any]]:
    """The sequences of a split of the run's data (its datamodule's `sequences(split)`, without the frame cache),
    framed as `dvo predict-seq` frames them at `size` (`LoadedNetwork.framing`), and what they are (`split`,
    `data`: the datamodule's class, `root`).

    Args:
        network: the loaded checkpoint or weights file.
        split: "train", "val" or "test".
        size: (H, W) of the frames (default: the network's framing).
        root: the data root instead of the configuration's (`data.init_args.root`, relative to the working
            directory); for rendered data also the rendered dataset's folder.

    Raises:
        ConfigError: the run configuration has no data section; `root` is not a folder; rendered data is not
            found (it is not rendered here).
    """
    raw = copy.deepcopy(network.config)
    if "data" not in raw:
        raise ConfigError(f"the run configuration has no data section: its {split} split is unknown")
    data = _run_data(raw, split, None if root is None else Path(root))
    settings = raw["data"]["init_args"]
    framing_size, camera = network.framing(size)
    readers = [SequenceReader(r.sequence, framing_size, camera=camera) for r in data.sequences(split)]
    return readers, {"split": split, "data": raw["data"]["class_path"], "root": settings.get("root")}


def export_checkpoint(ckpt: str | Path, fmt: ExportFormat | str, out: str | Path, config: Path | None = None,
                      size: tuple[int, int] | None = None, seq_len: int | None = None,
                      dataset: str | None = None, precision: Precision | str = Precision.FP32,
                      calibration_windows: int = CALIBRATION_WINDOWS,
                      data_root: str | Path | None = None, float_layers: Sequence[str] | None = None,
                      method: str | None = None) -> tuple[Path, ExportMetadata, WindowStep]:
    """Export a checkpoint of `dvo fit` (or its run directory).

    Args:
        ckpt: the checkpoint, or a run directory (its `checkpoints/last.ckpt`).
        fmt: "torch-export" (a .pt2 file) or "onnx" (a .onnx file).
        out: the file to write; its suffix must be the format's.
        config: the run configuration (default: `config.yaml` of the run).
        size: (H, W) of the frames (default: the run's training size).
        seq_len: window length T (default: the module's `eval_seq_len`).
        dataset: the dataset whose memory thresholds to bake in (default: the network's own).
        precision: "fp32", "bf16" (torch-export) or "int8" (onnx; `check_precision` refuses the others).
        calibration_windows: windows of the training split int8 is calibrated on.
        data_root: int8: the run's data root instead of its configuration's (`split_readers`).
        float_layers: int8: the modules whose convolutions stay float32 (`dvo.export.quantize.float_nodes`;
            default `INT8_FLOAT_LAYERS`), stated in the record's calibration.
        method: int8: how the activation ranges are calibrated (`dvo.export.quantize.CALIBRATION_METHODS`;
            default `CALIBRATION_METHOD`), stated in the record's calibration.

    Returns:
        the file written, its metadata and the eager float32 step it was exported from.
    """
    fmt, out, ckpt = choice(ExportFormat, fmt, "--format"), Path(out), resolve_checkpoint(ckpt)
    precision = choice(Precision, precision, "--precision")
    check_precision(precision, fmt.value)
    for option, value in (("--data-root", data_root), ("--float-layers", float_layers),
                          ("--calibration-method", method)):
        if value is not None and precision is not Precision.INT8:
            raise ConfigError(f"{option} is read by --precision int8, not {precision.value}")
    float_layers = INT8_FLOAT_LAYERS if float_layers is None else tuple(float_layers)
    method = method or CALIBRATION_METHOD
    settings = calibration_method(method)  # an unknown method: refused before anything runs
    if calibration_windows < 1:
        raise ConfigError(f"--calibration-windows must be at least 1, got {calibration_windows}")
    if out.suffix != fmt.suffix:
        raise ConfigError(f"--out {out}: a {fmt.value} program is written to a {fmt.suffix} file")
    if out.is_dir():
        raise ConfigError(f"--out {out} is a folder; name the file to write")
    if seq_len is not None and seq_len < 2:
        raise ConfigError(f"--seq-len must be at least 2 (a window of one pair), got {seq_len}")
    network = load_network(ckpt, config)
    module = network.module
    size = size or trained_size(network.config)
    if size is None:
        raise ConfigError(f"{ckpt}: the run does not record its image size (data.init_args.image_size): pass --size")
    size = cast("tuple[int, int]", tuple(size))
    step = WindowStep(module.network, export_thresholds(module, dataset))
    window = seq_len or module.eval_seq_len
    calibration = None
    if precision is Precision.INT8:
        float_nodes(step_convolutions(step), float_layers)  # a name that is no module: refused before the export
        calibration = CalibrationWindows(*split_readers(network, "train", size, data_root), window, calibration_windows)
    _, camera = network.framing(size)
    metadata = ExportMetadata(format_version=FORMAT_VERSION, image_size=size, window=window, stride=window - 1,
                              mode=module.network.mode.value, thresholds=step.thresholds, source=str(ckpt),
                              dvo_version=dvo.__version__, precision=precision.value,
                              calibration=None if calibration is None else {**calibration.record, **settings,
                                                                            "float_layers": list(float_layers)},
                              camera=None if camera is None else camera.to_dict())
    if calibration is not None:
        return write_int8(step, metadata, out, calibration, float_layers, method), metadata, step
    program = WindowStep(module.network, step.thresholds, torch.bfloat16) if precision is Precision.BF16 else step
    return write_program(program, metadata, out, fmt), metadata, step


def check_export(path: Path, step: WindowStep, seed: int = CHECK_SEED) -> float:
    """Largest absolute difference between the file's and the eager (float32) step's poses on a window of random
    frames."""
    program = load_exported(path)
    frames = np.random.default_rng(seed).integers(0, 256, program.metadata.input_shape, dtype=np.uint8)
    with torch.no_grad():
        eager = step(torch.from_numpy(frames)).numpy()
    return float(np.abs(program(frames) - eager).max())
