"""int8 programs: ONNX Runtime's static quantisation of the float32 ONNX window step, calibrated on real windows.

    fp32 ONNX --(ONNX Runtime, basic graph optimisations: batch norm folded into the convolutions, constants
    folded)--> fp32 optimised --(quantize_static: QDQ, the convolutions, int8 weights per output channel,
    uint8 activations, ranges of the 99.9th percentile over the calibration windows)--> int8 ONNX

The activation ranges come from `CalibrationWindows`: windows of T consecutive frames of the training split,
spread evenly over its sequences, framed as `dvo predict-seq` frames them (the network's camera or size), so
the ranges are those the program meets in use. Folding batch norm first lets ONNX Runtime fuse every
quantised convolution into one integer kernel (QLinearConv); `quant_pre_process` would fold it too, but its
symbolic shape inference fails on the exported graph. The calibration data is stated in the program's record
(`ExportMetadata.calibration`).
"""

from __future__ import annotations

import contextlib
import io
import logging
import re
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dvo.atomic import replacing
from dvo.data.sequence import FrameSource
from dvo.errors import ConfigError, DataError
from dvo.export.metadata import INPUT_NAME, METADATA_KEY, ExportMetadata
from dvo.export.program import ExportFormat, WindowStep, write_program

CALIBRATION_WINDOWS = 16  # default of `dvo export --calibration-windows`
# Only convolutions: they are 99 % of the arithmetic (the encoder, the ConvLSTMs' gates, Refining's fusion), and
# the graph's matrix products include the SE(3) maps and the pose composition, which int8 would break (rotations
# 1e-2 from orthonormal, measured); the heads' linear layers, attention, gates' nonlinearities stay float32.
QUANTIZED_OPS = ("Conv",)
# `dvo export --calibration-method`: how the activation ranges are read from the calibration windows (ONNX
# Runtime's methods). Measured on the shipped demo network (docs/prediction.md, "How the activation ranges are
# calibrated"): the ranges of the 99.9th percentile lose the least (t_rel +0.22 points, 0.027 m per frame on the
# real road); MinMax's +0.50 and 0.058, Entropy's as MinMax's.
CALIBRATION_METHODS = {"percentile": "Percentile", "minmax": "MinMax", "entropy": "Entropy"}
CALIBRATION_METHOD = "percentile"
CALIBRATION_PERCENTILE = 99.9
# convolutions kept float32 by default (`dvo export --float-layers`): none. Measured per layer on the shipped demo
# network with percentile ranges (docs/prediction.md, "How the activation ranges are calibrated"), no layer carries
# what int8 loses: keeping one float32 moves t_rel about as much as its rounding noise
INT8_FLOAT_LAYERS: tuple[str, ...] = ()


def spread_windows(lengths: Sequence[int], window: int, count: int) -> list[tuple[int, int]]:
    """(sequence, first frame) of `count` windows of `window` consecutive frames spread evenly over sequences of
    `lengths` frames (all of them when there are fewer).

    Raises:
        DataError: no sequence has `window` frames.
    """
    starts = [(i, a) for i, n in enumerate(lengths) for a in range(n - window + 1)]
    if not starts:
        raise DataError(f"no calibration window: the training split has no sequence of {window} frames")
    picked = np.unique(np.linspace(0, len(starts) - 1, min(count, len(starts))).round().astype(int))
    return [starts[k] for k in picked]


class CalibrationWindows:
    """Windows of T frames of some sequences for int8 calibration, read one at a time.

    Args:
        readers: the sequences, framed as the program takes them ((3, H, W) uint8 at its size).
        source: what the sequences are (`split`, `data`, `root`), for the record.
        window: T.
        count: windows wanted (`spread_windows`).
    """

    def __init__(self, readers: Sequence[FrameSource], source: dict[str, Any], window: int, count: int) -> None:
        self.readers, self.source, self.window = readers, source, window
        self.picked = spread_windows([len(r) for r in readers], window, count)

    def __iter__(self) -> Iterator[np.ndarray]:
        """Each window, (T, 3, H, W) uint8."""
        for i, a in self.picked:
            yield self.readers[i].frames(range(a, a + self.window)).numpy()

    @property
    def record(self) -> dict[str, Any]:
        """The calibration data as `ExportMetadata.calibration` states it."""
        names = sorted({self.readers[i].name for i, _ in self.picked})
        return {**self.source, "sequences": names, "windows": len(self.picked),
                "frames": len(self.picked) * self.window}


def calibration_method(method: str) -> dict[str, Any]:
    """The record of a calibration method (`CALIBRATION_METHODS`): ONNX Runtime's name, and the percentile.

    Raises:
        ConfigError: an unknown method (the message lists them).
    """
    if method not in CALIBRATION_METHODS:
        raise ConfigError(f"--calibration-method {method}: choose one of {', '.join(CALIBRATION_METHODS)}")
    percentile = {"percentile": CALIBRATION_PERCENTILE} if method == "percentile" else {}
    return {"method": CALIBRATION_METHODS[method], **percentile}


def _optimised(model: Path, out: Path) -> Path:
    """The model after ONNX Runtime's basic (hardware-independent) graph optimisations, saved to `out`."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_BASIC
    options.optimized_model_filepath = str(out)
    ort.InferenceSession(str(model), options, providers=["CPUExecutionProvider"])
    return out


def layer_of(weight: str) -> str:
    """The network's module a convolution weight of the optimised graph belongs to: its parameter name without
    `.weight`, whatever ONNX Runtime's batch-norm folding (`ConvBnFusion_W_` prefix) and the unrolled loops'
    copies (`_token_<k>` suffix) made of it (`network.refining.fuse.0.0`)."""
    name = re.sub(r"_token_\d+$", "", weight.removeprefix("ConvBnFusion_W_"))
    return name.removesuffix(".weight")


def conv_layers(model: Path) -> dict[str, list[str]]:
    """Module name -> the names of its convolution nodes in the ONNX file `model` (one node per call: the loops
    over the window are unrolled, so a ConvLSTM's gate convolution has one node per frame)."""
    import onnx

    layers: dict[str, list[str]] = {}
    for node in onnx.load(str(model), load_external_data=False).graph.node:
        if node.op_type in QUANTIZED_OPS:
            layers.setdefault(layer_of(node.input[1]), []).append(node.name)
    return layers


def step_convolutions(step: WindowStep) -> dict[str, list[str]]:
    """Module name -> [itself] for each convolution of `step` (the names `conv_layers` finds in its graph)."""
    import torch

    return {name: [name] for name, module in step.named_modules() if isinstance(module, torch.nn.Conv2d)}


def float_nodes(layers: dict[str, list[str]], float_layers: Sequence[str]) -> list[str]:
    """The nodes of the modules named (or under a module named) in `float_layers`.

    Raises:
        ConfigError: a name that is no convolution module nor a prefix of one (the message lists them).
    """
    nodes = []
    for name in float_layers:
        matched = [layer for layer in layers if layer == name or layer.startswith(f"{name}.")]
        if not matched:
            raise ConfigError(f"--float-layers {name}: no convolution of the network is or is under it; they are "
                              f"{', '.join(layers)}")
        nodes += [node for layer in matched for node in layers[layer]]
    return nodes


def quantize_onnx(fp32: Path, path: Path, calibration: Iterable[np.ndarray], metadata: ExportMetadata,
                  float_layers: Sequence[str] = (), cache: Path | None = None,
                  method: str = CALIBRATION_METHOD) -> Path:
    """Quantise the float32 program `fp32` (a file of `write_program`) to int8 at `path` (not atomically: see
    `write_int8`), the convolutions of `float_layers` (`float_nodes`) kept float32, the activation ranges by
    `method` (`calibration_method`), `metadata` inside.

    `cache`: ONNX Runtime's calibration cache (the activation ranges, JSON): read when it exists, else
    written after calibrating, so that variants of one program (other `float_layers`) calibrate once.
    """
    import onnx
    from onnxruntime.quantization import (
        CalibrationDataReader,
        CalibrationMethod,
        QuantFormat,
        QuantType,
        quantize_static,
    )

    class Reader(CalibrationDataReader):
        def __init__(self) -> None:
            self.windows = iter(calibration)

        def get_next(self) -> dict[str, np.ndarray] | None:
            frames = next(self.windows, None)
            return None if frames is None else {INPUT_NAME: frames}

    settings = calibration_method(method)
    root = logging.getLogger()
    level, root.level = root.level, max(root.level, logging.ERROR)  # onnxruntime advises quant_pre_process: see above
    try:
        # redirect_stdout: the histogram calibrators print their progress ("Collecting tensor data ...")
        with tempfile.TemporaryDirectory(dir=path.parent, prefix=".dvo-int8-") as folder, \
                contextlib.redirect_stdout(io.StringIO()):
            optimised = _optimised(fp32, Path(folder) / "optimised.onnx")
            exclude = float_nodes(conv_layers(optimised), float_layers)
            quantize_static(optimised, path, Reader(), quant_format=QuantFormat.QDQ,
                            op_types_to_quantize=list(QUANTIZED_OPS), per_channel=True,
                            activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8,
                            calibrate_method=getattr(CalibrationMethod, settings["method"]),
                            extra_options={"CalibPercentile": settings["percentile"]} if "percentile" in settings
                            else {}, nodes_to_exclude=exclude, calibration_cache_path=cache)
    finally:
        root.setLevel(level)
    model = onnx.load(str(path))
    del model.metadata_props[:]
    model.metadata_props.add(key=METADATA_KEY, value=metadata.to_json())
    onnx.save(model, str(path))
    return path


def write_int8(step: WindowStep, metadata: ExportMetadata, path: str | Path, calibration: Iterable[np.ndarray],
               float_layers: Sequence[str] = (), method: str = CALIBRATION_METHOD) -> Path:
    """Export `step` as float32 ONNX, quantise it on the (T, 3, H, W) uint8 windows of `calibration`
    (`CalibrationWindows`), the convolutions of `float_layers` kept float32 (`quantize_onnx`), and write the int8
    program with `metadata` inside to `path`, atomically (the float32 and intermediate files live in a temporary
    folder beside it)."""
    path = Path(path)
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".dvo-int8-") as folder, replacing(path) as tmp:
        fp32 = write_program(step, metadata, Path(folder) / "fp32.onnx", ExportFormat.ONNX)
        quantize_onnx(fp32, Path(tmp), calibration, metadata, float_layers, method=method)
    return path
