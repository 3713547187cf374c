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

Precisions (`dvo export --precision`, docs/prediction.md "Precisions, measured"):

* `precision`: the shipped demo network (weights/kitti-synthetic.ckpt) as fp32 ONNX, int8 ONNX (calibrated on
  `dvo export`'s default windows of its training split), fp32 and bf16 `.pt2`. Each predicts the demo's held-out
  sequences 40-43 (the rendered training data: `BENCH_EXPORT_DATA`, default data/synthetic) and the real KITTI 06
  sample (../shared/data, image_0) as `dvo predict-seq` predicts them (`predict_reader`); figures: t_rel, r_rel,
  speed and yaw-rate correlation (Avg of the sequences), KITTI 06's mean per-frame speed and the mean absolute
  per-frame difference from fp32 (speed, and the step's translation vector) in metres; then frames/s of each
  program on one window of real frames, interleaved repeats. Without the weights or the data it is skipped.
* `int8-layers`: the calibration methods and the per-layer sensitivity of int8: the demo network with every
  convolution int8 by each calibration method, then (by the default method) with each convolution module (and
  each of encoder, tracking, refining) kept float32 alone; each variant's t_rel, speed and yaw-rate correlation
  minus fp32's, and KITTI 06's mean |speed - fp32|.
* `paper-int8`: the paper-width network (width 1, 1280x384, T = 11, random weights) as fp32 and int8 ONNX
  (calibrated on one window of random frames: the speed does not depend on the ranges) and bf16 `.pt2`,
  interleaved windows.

bf16 runs where the CPU multiplies bfloat16 natively (`dvo.export.precision`); elsewhere oneDNN emulates it: its
accuracy is bf16's, its speed is not (the figure says so).
"""

from __future__ import annotations

import copy
import dataclasses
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
from dvo.core.motion import frame_motion
from dvo.core.poses import relative_poses
from dvo.core.trajectory import Trajectory
from dvo.data.sequence import Sequence, SequenceReader
from dvo.evaluation import evaluate_kitti_sequences
from dvo.export.checkpoint import export_checkpoint, split_readers
from dvo.export.metadata import FORMAT_VERSION, ExportMetadata
from dvo.export.precision import BF16_FLAGS, cpu_flags
from dvo.export.predict import LoadedProgram, load_program
from dvo.export.program import ExportFormat, WindowStep, write_program
from dvo.export.quantize import (
    CALIBRATION_METHOD,
    CALIBRATION_METHODS,
    CALIBRATION_WINDOWS,
    CalibrationWindows,
    calibration_method,
    quantize_onnx,
    step_convolutions,
    write_int8,
)
from dvo.export.runtime import load_exported
from dvo.inference import LoadedNetwork, load_network, predict_reader
from dvo.model import AdaptiveMemoryVO
from dvo.real_footage import REAL_DATA, REAL_SAMPLES
from dvo.report import relative_to_first

SUITE = "export"
WINDOW = 11
PRESETS = {"small": (1 / 16, 128, 384, 7), "paper": (1.0, 384, 1280, 3)}  # width, H, W, repeats
PRESETS_ENV = "BENCH_EXPORT_PRESETS"  # comma-separated preset names; all when unset
ROOT = Path(__file__).resolve().parents[1]
DEMO_WEIGHTS = ROOT / "weights" / "kitti-synthetic.ckpt"
DATA_ENV = "BENCH_EXPORT_DATA"  # the demo's data root (its rendered training data), default data/synthetic
DEMO_REPEATS = 15  # interleaved windows of each demo program
PAPER_INT8_REPEATS = 3
# name -> (--precision, --format) of the demo's programs; fp32 ONNX is the reference
DEMO_PROGRAMS = {"fp32 onnx": ("fp32", "onnx"), "int8 onnx": ("int8", "onnx"), "fp32 .pt2": ("fp32", "torch-export"),
                 "bf16 .pt2": ("bf16", "torch-export")}
REFERENCE = "fp32 onnx"
ACCURACY = ("t_rel", "r_rel", "speed_corr", "yaw_corr")
UNITS = {"t_rel": "%", "r_rel": "deg/100m", "speed_corr": "corr", "yaw_corr": "corr"}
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


def _bf16_note() -> str:
    native = set(BF16_FLAGS) & cpu_flags()
    return "native bfloat16" if native else f"bfloat16 emulated by oneDNN (this CPU has no {' or '.join(BF16_FLAGS)})"


def _demo_programs(folder: Path, data_root: Path, network: LoadedNetwork) -> dict[str, LoadedProgram]:
    """The demo network's programs (`DEMO_PROGRAMS`), written by `dvo export`'s function; bf16 also on a CPU
    that `dvo export` refuses it on (its arithmetic emulated: the accuracy is bf16's)."""
    paths: dict[str, Path] = {}
    for name, (precision, fmt) in DEMO_PROGRAMS.items():
        path = folder / f"demo-{precision}{ExportFormat(fmt).suffix}"
        if precision == "bf16":
            fp32 = paths["fp32 .pt2"]
            metadata = dataclasses.replace(load_exported(fp32).metadata, precision="bf16")
            step = WindowStep(network.module.network, metadata.thresholds, torch.bfloat16)
            write_program(step, metadata, path, ExportFormat(fmt))
        else:
            export_checkpoint(DEMO_WEIGHTS, fmt, path, precision=precision,
                              data_root=data_root if precision == "int8" else None)
        paths[name] = path
    return {name: load_program(path) for name, path in paths.items()}


def _step_difference(poses: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Mean absolute difference of the per-frame speeds, and mean length of the difference of the per-frame
    translation vectors, of two trajectories of the same frames (metres)."""
    speed, reference_speed = frame_motion(poses)[0], frame_motion(reference)[0]
    steps, reference_steps = relative_poses(poses)[:, :3, 3], relative_poses(reference)[:, :3, 3]
    return float(np.abs(speed - reference_speed).mean()), float(np.linalg.norm(steps - reference_steps, axis=1).mean())


def _accuracy(program: LoadedProgram, tests: list[SequenceReader],
              sample: Sequence | None) -> tuple[dict[str, float], np.ndarray | None]:
    """`program`'s KITTI figures (`ACCURACY`, the Avg of the rendered `tests`) and its (N, 4, 4) poses of the real
    `sample`, predicted as `dvo predict-seq` predicts."""
    pairs = {}
    for reader in tests:
        assert reader.poses is not None  # rendered sequences have their truth
        pairs[reader.name] = (relative_to_first(Trajectory(reader.poses, reader.timestamps)),
                              predict_reader(program.module, reader).trajectory)
    scores = evaluate_kitti_sequences(pairs)["average"]
    real = None if sample is None else predict_reader(program.module, program.reader(sample)).trajectory.poses.numpy()
    return {key: float(scores[key]) for key in ACCURACY}, real


def _demo_inputs(run: str) -> tuple[LoadedNetwork, Path, list[SequenceReader], Sequence | None] | None:
    """The shipped demo network, its data root (`DATA_ENV`), its rendered test sequences and the real KITTI 06
    sample (None without ../shared/data); None, said, without the weights or the data."""
    data_root = Path(os.environ.get(DATA_ENV, ROOT / "data" / "synthetic"))
    real = (ROOT / REAL_DATA).resolve()
    if not DEMO_WEIGHTS.is_file() or not data_root.is_dir():
        print(f"export {run}: skipped ({DEMO_WEIGHTS} or the demo's data {data_root} ({DATA_ENV}) missing)")
        return None
    network = load_network(DEMO_WEIGHTS)
    tests, _ = split_readers(network, "test", root=data_root)
    return network, data_root, tests, REAL_SAMPLES[0].read(real) if real.is_dir() else None


def _precisions() -> list[Result]:
    inputs = _demo_inputs("precision")
    if inputs is None:
        return []
    network, data_root, tests, sample = inputs
    kitti = REAL_SAMPLES[0]
    threads = torch.get_num_threads()
    note = f"{DEMO_WEIGHTS.name}, 64x192, T=11, CPU, {threads} threads"
    results = []
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        programs = _demo_programs(Path(folder), data_root, network)
        results.append(Result(SUITE, "demo programs written", time.perf_counter() - start, "s", note))
        poses: dict[str, dict[str, np.ndarray]] = {}
        sequences = " ".join(r.name for r in tests)
        for name, program in programs.items():
            scores, real_poses = _accuracy(program, tests, sample)
            results += [Result(SUITE, f"demo {name} {key}", scores[key], UNITS[key],
                               f"{note}, Avg of the rendered test sequences {sequences}") for key in ACCURACY]
            if real_poses is not None:
                poses[name] = {kitti.key: real_poses}
        for name in programs:
            results += [Result(SUITE, f"demo {name} - {REFERENCE} {key}",
                               _value(results, f"demo {name} {key}") - _value(results, f"demo {REFERENCE} {key}"),
                               UNITS[key], note) for key in ACCURACY if name != REFERENCE]
        if sample is not None:
            assert sample.poses is not None  # the real sample has its truth
            truth = float(frame_motion(sample.poses)[0].mean())
            where = f"real {kitti.key} ({len(sample)} frames, {kitti.camera}; the truth {truth:.3f} m/frame), {note}"
            for name, trajectories in poses.items():
                real_poses = trajectories[kitti.key]
                speed = float(frame_motion(real_poses)[0].mean())
                results.append(Result(SUITE, f"demo {name} {kitti.key} speed", speed, "m/frame", where))
                if name != REFERENCE:
                    speed, step = _step_difference(real_poses, poses[REFERENCE][kitti.key])
                    results.append(Result(SUITE, f"demo {name} {kitti.key} |speed - {REFERENCE}|", speed, "m/frame",
                                          f"{where}, mean over frames"))
                    results.append(Result(SUITE, f"demo {name} {kitti.key} |step - {REFERENCE}|", step, "m/frame",
                                          f"{where}, mean over frames of the step's translation difference"))
        window = tests[0].frames(range(WINDOW)).numpy()
        for program in programs.values():  # warm-up
            program.module(window)
        times: dict[str, list[float]] = {name: [] for name in programs}
        for _ in range(DEMO_REPEATS):
            for name, program in programs.items():
                times[name].append(_timed(lambda p=program.module: p(window)))
    fps = {name: (WINDOW - 1) / statistics.median(t) for name, t in times.items()}
    speed_note = f"{note}, median of {DEMO_REPEATS} interleaved windows of {tests[0].name}'s frames"
    for name, value in fps.items():
        bf16 = f", {_bf16_note()}" if name.startswith("bf16") else ""
        results.append(Result(SUITE, f"demo {name}", value, "frames/s", speed_note + bf16))
        if name != REFERENCE:
            results.append(Result(SUITE, f"demo {name} / {REFERENCE}", value / fps[REFERENCE], "ratio",
                                  speed_note + bf16))
    return results


def _value(results: list[Result], name: str) -> float:
    return next(r.value for r in results if r.name == name)


def _int8_layers() -> list[Result]:
    """Per-layer sensitivity of int8: the demo network quantised with every convolution int8 by each calibration
    method, then, by the default method, with each convolution module (and each of encoder, tracking, refining)
    kept float32 alone; figures beside fp32 ONNX. One calibration (ONNX Runtime's cache) serves the layer variants."""
    inputs = _demo_inputs("int8-layers")
    if inputs is None:
        return []
    network, data_root, tests, sample = inputs
    kitti = REAL_SAMPLES[0]
    note = f"{DEMO_WEIGHTS.name}, 64x192, T=11, Avg of the rendered test sequences {' '.join(r.name for r in tests)}"
    results = []
    with tempfile.TemporaryDirectory() as folder:
        fp32, metadata, step = export_checkpoint(DEMO_WEIGHTS, "onnx", Path(folder) / "fp32.onnx")
        reference, reference_real = _accuracy(load_program(fp32), tests, sample)
        calibration = CalibrationWindows(*split_readers(network, "train", root=data_root), metadata.window,
                                         CALIBRATION_WINDOWS)
        convolutions = list(step_convolutions(step))
        variants: list[tuple[str, str, tuple[str, ...]]] = [(f"int8 {m}", m, ()) for m in CALIBRATION_METHODS]
        variants += [(f"int8 float {name}", CALIBRATION_METHOD, (name,))
                     for name in [*convolutions, "network.encoder", "network.tracking", "network.refining"]]
        cache = Path(folder) / "calibration.json"
        for label, method, kept in variants:
            record = {**calibration.record, **calibration_method(method), "float_layers": list(kept)}
            int8_metadata = dataclasses.replace(metadata, precision="int8", calibration=record)
            path = quantize_onnx(fp32, Path(folder) / "int8.onnx", calibration, int8_metadata, kept,
                                 cache if kept else None, method)
            scores, real_poses = _accuracy(load_program(path), tests, sample)
            where = f"{note}; calibration {method}"
            results += [Result(SUITE, f"{label} {key} - fp32", scores[key] - reference[key], UNITS[key], where)
                        for key in ("t_rel", "speed_corr", "yaw_corr")]
            if real_poses is not None and reference_real is not None:
                speed, _ = _step_difference(real_poses, reference_real)
                results.append(Result(SUITE, f"{label} {kitti.key} |speed - fp32|", speed, "m/frame",
                                      f"{where}; real {kitti.key}, mean over frames"))
    return results


def _paper_int8() -> list[Result]:
    width, H, W, _ = PRESETS["paper"]
    torch.manual_seed(0)
    step = WindowStep(AdaptiveMemoryVO(mode="full", width=width), (0.005, 0.6))
    metadata = ExportMetadata(FORMAT_VERSION, (H, W), WINDOW, WINDOW - 1, "full", step.thresholds, "random init",
                              "bench")
    frames = np.random.default_rng(0).integers(0, 256, metadata.input_shape, dtype=np.uint8)
    threads = torch.get_num_threads()
    note = f"full, width {width:g}, {W}x{H}, T={WINDOW}, batch 1, CPU, {threads} threads"
    setup = {}
    with tempfile.TemporaryDirectory() as folder:
        fp32, int8 = Path(folder) / "fp32.onnx", Path(folder) / "int8.onnx"
        setup["fp32 onnx export"] = _timed(lambda: write_program(step, metadata, fp32, ExportFormat.ONNX))
        int8_metadata = dataclasses.replace(metadata, precision="int8")
        setup["int8 onnx export and calibration"] = _timed(lambda: write_int8(step, int8_metadata, int8, [frames]))
        bf16 = Path(folder) / "bf16.pt2"
        bf16_metadata = dataclasses.replace(metadata, precision="bf16")
        bf16_step = WindowStep(step.network, step.thresholds, torch.bfloat16)
        setup["bf16 .pt2 export"] = _timed(lambda: write_program(bf16_step, bf16_metadata, bf16,
                                                                 ExportFormat.TORCH_EXPORT))
        backends = {"fp32 onnxruntime": load_exported(fp32, threads=threads),
                    "int8 onnxruntime": load_exported(int8, threads=threads),
                    "bf16 .pt2": load_exported(bf16, threads=threads)}
        outputs = {name: backend(frames) for name, backend in backends.items()}  # warm-up
        times: dict[str, list[float]] = {name: [] for name in backends}
        for _ in range(PAPER_INT8_REPEATS):
            for name, backend in backends.items():
                times[name].append(_timed(lambda b=backend: b(frames)))
    ms = {name: 1e3 * statistics.median(t) / (WINDOW - 1) for name, t in times.items()}
    timing = f"{note}, median of {PAPER_INT8_REPEATS} interleaved windows"
    results = [Result(SUITE, f"paper {name}", value, "ms/frame", timing) for name, value in ms.items()]
    results.append(Result(SUITE, "paper fp32 / int8 onnxruntime time", ms["fp32 onnxruntime"] / ms["int8 onnxruntime"],
                          "ratio", timing + " (int8's speed-up)"))
    results.append(Result(SUITE, "paper fp32 onnxruntime / bf16 .pt2 time", ms["fp32 onnxruntime"] / ms["bf16 .pt2"],
                          "ratio", f"{timing} (bf16's speed-up; {_bf16_note()})"))
    results.append(Result(SUITE, "paper int8 max |pose - fp32| (random weights)",
                          float(np.abs(outputs["int8 onnxruntime"] - outputs["fp32 onnxruntime"]).max()), "m",
                          "one window of random frames, random weights: the program runs, not its accuracy"))
    results += [Result(SUITE, f"paper {name}", seconds, "s", note) for name, seconds in setup.items()]
    return results


RUNS: dict[str, Callable[[], list[Result]]] = {"precision": _precisions, "int8-layers": _int8_layers,
                                               "paper-int8": _paper_int8}


def run() -> list[Result]:
    selected = os.environ.get(PRESETS_ENV)
    names = [*PRESETS, *RUNS]
    presets = [p.strip() for p in selected.split(",")] if selected else names
    if unknown := sorted(set(presets) - set(names)):
        raise ValueError(f"{PRESETS_ENV}: unknown presets {unknown}; choose from {sorted(names)}")
    return [r for preset in presets for r in (_preset(preset) if preset in PRESETS else RUNS[preset]())]
