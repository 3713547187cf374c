"""Export benchmarks: frames/s of the window step (`dvo.export.program.WindowStep`) eager (also with every
tensor channels-last), torch.compile'd, as the exported `.pt2` program and in ONNX Runtime, side by side on the
CPU, and the arithmetic each runs at (FLOPs of a window counted by torch, over its time).

One call runs one window of T uint8 frames (batch 1, encoder included, no gradients); with `dvo predict-seq`'s
stride T - 1 a window emits T - 1 new frames, so frames/s = (T - 1) / median window time. Repeats are
interleaved over the backends, so that load from other processes hits all alike; every backend runs once
before the timing (torch.compile compiles then: that first call's time is a figure of its own). ONNX
Runtime gets as many threads as torch. Each backend's poses are compared with the eager ones.
Presets: `small` (width 1/16, 128x384) and `paper` (width 1, 1280x384, a few windows), both the `full`
network at T = 11. `BENCH_EXPORT_PRESETS=small python -m benchmarks export` runs only the small one.
"""

from __future__ import annotations

import copy
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from benchmarks.common import Result
from dvo.export.metadata import FORMAT_VERSION, ExportMetadata
from dvo.export.program import ExportFormat, WindowStep, write_program
from dvo.export.runtime import load_exported
from dvo.model import AdaptiveMemoryVO

SUITE = "export"
WINDOW = 11
PRESETS = {"small": (1 / 16, 128, 384, 7), "paper": (1.0, 384, 1280, 3)}  # width, H, W, repeats
PRESETS_ENV = "BENCH_EXPORT_PRESETS"  # comma-separated preset names; all when unset
Backend = Callable[[np.ndarray], np.ndarray]  # (T, 3, H, W) uint8 -> (T, 4, 4) float32


def _timed(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def _backends(step: WindowStep, metadata: ExportMetadata, folder: Path,
              frames: np.ndarray) -> tuple[dict[str, Backend], dict[str, float], dict[str, str]]:
    """The backends that work here, seconds each took to prepare (export, compile), and why others did not."""

    @torch.no_grad()
    def eager(x: np.ndarray) -> np.ndarray:
        return step(torch.from_numpy(x)).numpy()

    channels_last = copy.deepcopy(step).to(memory_format=torch.channels_last)

    @torch.no_grad()
    def eager_channels_last(x: np.ndarray) -> np.ndarray:
        return channels_last(torch.from_numpy(x)).numpy()

    backends, setup, skipped = {"eager": eager, "eager channels-last": eager_channels_last}, {}, {}
    compiled = torch.compile(step)

    @torch.no_grad()
    def compiled_step(x: np.ndarray) -> np.ndarray:
        return compiled(torch.from_numpy(x)).numpy()

    try:
        setup["torch.compile first call"] = _timed(lambda: compiled_step(frames))
        backends["torch.compile"] = compiled_step
    except Exception as err:  # inductor needs a C++ compiler on the CPU; any failure skips the backend
        skipped["torch.compile"] = f"{type(err).__name__}: {str(err).strip().splitlines()[0][:160]}"
    for fmt, name in ((ExportFormat.TORCH_EXPORT, "torch.export .pt2"), (ExportFormat.ONNX, "onnxruntime")):
        path = folder / f"step{fmt.suffix}"
        setup[f"{fmt.value} export"] = _timed(lambda f=fmt, p=path: write_program(step, metadata, p, f))
        backends[name] = load_exported(path, threads=torch.get_num_threads())
    return backends, setup, skipped


def _preset(preset: str) -> list[Result]:
    width, H, W, repeats = PRESETS[preset]
    torch.manual_seed(0)
    step = WindowStep(AdaptiveMemoryVO(mode="full", width=width), (0.005, 0.6))
    metadata = ExportMetadata(FORMAT_VERSION, (H, W), WINDOW, WINDOW - 1, "full", step.thresholds, "random init",
                              "bench")
    frames = np.random.default_rng(0).integers(0, 256, metadata.input_shape, dtype=np.uint8)
    note = f"full, width {width:g}, {W}x{H}, T={WINDOW}, batch 1, CPU, {torch.get_num_threads()} threads"
    with tempfile.TemporaryDirectory() as folder:
        backends, setup, skipped = _backends(step, metadata, Path(folder), frames)
        # warm-up, and the poses; the eager one also counts the window's floating-point operations (torch's
        # FlopCounterMode: convolutions and matrix products, a multiply-add counted as 2)
        with FlopCounterMode(display=False) as counter:
            reference = {"eager": backends["eager"](frames)}
        reference |= {name: backend(frames) for name, backend in backends.items() if name != "eager"}
        times: dict[str, list[float]] = {name: [] for name in backends}
        for _ in range(repeats):
            for name, backend in backends.items():
                times[name].append(_timed(lambda b=backend: b(frames)))
    fps = {name: (WINDOW - 1) / statistics.median(t) for name, t in times.items()}
    gflop = counter.get_total_flops() / (WINDOW - 1) / 1e9
    results = [Result(SUITE, f"{preset} {name}", value, "frames/s", f"{note}, median of {repeats} windows")
               for name, value in fps.items()]
    results.append(Result(SUITE, f"{preset} GFLOP per frame", gflop, "GFLOP", f"{note}, FlopCounterMode"))
    results += [Result(SUITE, f"{preset} {name} arithmetic rate", value * gflop, "GFLOP/s", note)
                for name, value in fps.items()]
    results += [Result(SUITE, f"{preset} {name}", float("nan"), "frames/s", f"skipped: {reason}")
                for name, reason in skipped.items()]
    results += [Result(SUITE, f"{preset} {name} / eager", fps[name] / fps["eager"], "ratio", note)
                for name in fps if name != "eager"]
    results += [Result(SUITE, f"{preset} {name} max |pose - eager|",
                       float(np.abs(reference[name] - reference["eager"]).max()), "m",
                       "one window of random frames, over translations (m) and rotation entries")
                for name in fps if name != "eager"]
    results += [Result(SUITE, f"{preset} {name}", seconds, "s", note) for name, seconds in setup.items()]
    return results


def run() -> list[Result]:
    selected = os.environ.get(PRESETS_ENV)
    presets = [p.strip() for p in selected.split(",")] if selected else list(PRESETS)
    if unknown := sorted(set(presets) - set(PRESETS)):
        raise ValueError(f"{PRESETS_ENV}: unknown presets {unknown}; choose from {sorted(PRESETS)}")
    return [r for preset in presets for r in _preset(preset)]
