"""The GPU check (`benchmarks/gpu.sh`): inference per frame and training steps per second of the paper-width
network, eager / torch.compile'd / bf16 / channels-last, side by side on one CUDA device; a 2-step DDP fit when
the machine has several GPUs. Writes `benchmarks/gpu_results.json`.

    benchmarks/gpu.sh                                  # on a CUDA machine
    python -m benchmarks.gpu_check --device cpu --tiny --backend aot_eager --out /tmp/gpu.json  # the code, on a CPU

Inference: one window of T uint8 frames at 1280x384 (`dvo.export.program.WindowStep`, the deployed step,
encoder included, batch 1, no gradients); `dvo predict-seq`'s stride T - 1 emits T - 1 new frames a window,
so ms/frame = median window time / (T - 1), for T = 5 and 11 (goal: under 5 ms a frame, T11 / T5 <= 1.10;
the paper reports 17.8 ms on a GTX 1080 Ti). Each variant's poses are compared with fp32 eager's.
Training: `VOModule.model_step` + backward + Adam on random batches of the paper preset's shape (4 windows of
11 frames at 1280x384, the full network at width 1, the paper's loss). Medians over repeats after warm-up
(the first call of a compiled variant compiles: its time is a figure of its own).
Without CUDA, `--device cuda` (the default) refuses with exit status 2 and writes nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path

import torch

from benchmarks.common import Result
from dvo.export.program import WindowStep
from dvo.geometry import integrate, pose_from_vec
from dvo.lit.vo_module import VOModule
from dvo.model import AdaptiveMemoryVO

SUITE = "gpu"
HERE = Path(__file__).resolve().parent
# (width, H, W, windows of the training batch, repeats): the paper's network, and a small one for CPUs.
SIZES = {"paper": (1.0, 384, 1280, 4, 10), "tiny": (1 / 16, 64, 192, 1, 2)}
THRESHOLDS = (0.005, 0.6)  # the paper's KITTI memory thresholds
# Variants: (torch.compile, bf16 autocast, channels-last).
VARIANTS = {"eager": (False, False, False), "bf16": (False, True, False), "bf16 channels-last": (False, True, True),
            "compile": (True, False, False), "compile bf16": (True, True, False)}


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _median_time(fn: Callable[[], object], device: torch.device, repeats: int) -> tuple[float, float]:
    """(first call's seconds, median seconds of `repeats` further calls)."""
    _sync(device)
    start = time.perf_counter()
    fn()
    _sync(device)
    first, times = time.perf_counter() - start, []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        _sync(device)
        times.append(time.perf_counter() - start)
    return first, statistics.median(times)


@contextmanager
def _autocast(device: torch.device, bf16: bool) -> Iterator[None]:
    with torch.autocast(device.type, dtype=torch.bfloat16) if bf16 else nullcontext():
        yield


def _network(width: float, channels_last: bool, backend: str | None, device: torch.device) -> AdaptiveMemoryVO:
    torch.manual_seed(0)
    torch._dynamo.reset()  # each compiled variant compiles afresh, for its shapes only
    network = AdaptiveMemoryVO(mode="full", width=width, memory_size=11).to(device)
    if channels_last:
        network.encoder.use_channels_last()
    if backend is not None:
        network.encoder.compile(backend=backend)
    return network


def inference(size: str, device: torch.device, backend: str) -> list[Result]:
    """ms per frame of each variant at T = 5 and 11, the T11 / T5 ratio, the poses against fp32 eager."""
    width, H, W, _, repeats = SIZES[size]
    results, per_frame = [], {}
    for T in (5, 11):
        frames = torch.randint(0, 256, (T, 3, H, W), dtype=torch.uint8, device=device)
        reference = None
        for name, (compiled, bf16, channels_last) in VARIANTS.items():
            step = WindowStep(_network(width, channels_last, backend if compiled else None, device), THRESHOLDS)

            @torch.no_grad()
            def run(step: WindowStep = step, bf16: bool = bf16, frames: torch.Tensor = frames) -> torch.Tensor:
                with _autocast(device, bf16):
                    return step(frames)

            first, seconds = _median_time(run, device, repeats)
            poses = run().float()
            reference = poses if reference is None else reference
            per_frame[name, T] = seconds * 1000 / (T - 1)
            results.append(Result(SUITE, f"inference {name} T={T}", per_frame[name, T], "ms/frame",
                                  f"{size} network {W}x{H}, median of {repeats}; goal < 5 ms",
                                  {"first_call_s": first, "max_translation_diff_m":
                                   float((poses[:, :3, 3] - reference[:, :3, 3]).abs().max())}))
    for name in VARIANTS:
        results.append(Result(SUITE, f"inference {name} T11/T5", per_frame[name, 11] / per_frame[name, 5], "ratio",
                              "goal <= 1.10"))
    return results


def _batch(B: int, T: int, H: int, W: int, device: torch.device) -> dict:
    """A random training batch of the paper preset's shape: images (B,T,3,H,W), poses (B,T,4,4), rel_poses."""
    generator = torch.Generator().manual_seed(0)
    # (translation, axis-angle) of a car: about 1 m forward a frame, small turns
    vectors = torch.randn(B, T - 1, 6, generator=generator) * torch.tensor([0.02, 0.02, 0.5, 0.002, 0.01, 0.002])
    rel = pose_from_vec(vectors + torch.tensor([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    return {"images": torch.rand(B, T, 3, H, W, generator=generator).to(device), "rel_poses": rel.to(device),
            "poses": integrate(rel).to(device), "dataset": ["kitti"] * B}


def training(size: str, device: torch.device, backend: str) -> list[Result]:
    """Training steps per second of each variant, and the peak GPU memory."""
    width, H, W, B, repeats = SIZES[size]
    batch, results = _batch(B, 11, H, W, device), []
    for name, (compiled, bf16, channels_last) in VARIANTS.items():
        torch._dynamo.reset()
        module = VOModule(AdaptiveMemoryVO(mode="full", width=width, memory_size=11), loss="paper",
                          compile_encoder=backend if compiled else None, channels_last=channels_last).to(device)
        optimizer = torch.optim.Adam(module.parameters(), lr=1e-4, betas=(0.9, 0.99), weight_decay=4e-4)
        if device.type == "cuda":
            torch.cuda.reset_peak_memory_stats(device)

        def step(module: VOModule = module, optimizer: torch.optim.Optimizer = optimizer, bf16: bool = bf16) -> None:
            optimizer.zero_grad(set_to_none=True)
            with _autocast(device, bf16):
                losses, _ = module.model_step(batch)
            losses["total"].backward()
            optimizer.step()

        first, seconds = _median_time(step, device, repeats)
        peak = torch.cuda.max_memory_allocated(device) / 2**20 if device.type == "cuda" else float("nan")
        results.append(Result(SUITE, f"training {name}", 1 / seconds, "steps/s",
                              f"{size} preset: {B} windows of 11 at {W}x{H}, median of {repeats}",
                              {"first_call_s": first, "peak_memory_mib": peak}))
    return results


def ddp(device: torch.device) -> list[Result]:
    """A 2-step DDP fit over every GPU (the demo preset on a small rendered dataset), when there are several."""
    count = torch.cuda.device_count() if device.type == "cuda" else 0
    if count < 2:
        return [Result(SUITE, "ddp 2-step fit", float("nan"), "s", f"not run: {count} GPU(s)")]
    with tempfile.TemporaryDirectory() as tmp:
        data = ["--data.init_args.root", tmp, "--data.init_args.sequences", "3", "--data.init_args.frames", "80",
                "--data.init_args.val_count", "1"]
        command = [sys.executable, "-m", "dvo.cli", "fit", "--config", "conf/demo.yaml", *data,
                   "--trainer.accelerator", "gpu", "--trainer.devices", str(count), "--trainer.strategy", "ddp",
                   "--trainer.max_steps", "2", "--trainer.val_check_interval", "2", "--runs_dir", tmp,
                   "--name", "ddp", "--wandb", "false"]
        start = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, cwd=HERE.parent)
        seconds = time.perf_counter() - start
    return [Result(SUITE, "ddp 2-step fit", seconds, "s", f"{count} GPUs, exit status {done.returncode}",
                   {"stderr_tail": done.stderr[-2000:] if done.returncode else ""})]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.gpu_check", description=__doc__.split("\n\n")[0])
    parser.add_argument("--device", default="cuda", help="cuda (default) or cpu")
    parser.add_argument("--tiny", action="store_true", help="the small network and images (a check of the code)")
    parser.add_argument("--backend", default="inductor", help="torch.compile backend of the compiled variants")
    parser.add_argument("--out", type=Path, default=HERE / "gpu_results.json", help="the results file")
    args = parser.parse_args(argv)
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        print(f"gpu_check: no CUDA device here (torch {torch.__version__}, built for CUDA "
              f"{torch.version.cuda or 'none'}): run it on a GPU machine; nothing written", file=sys.stderr)
        return 2
    size = "tiny" if args.tiny else "paper"
    os.environ.setdefault("WANDB_MODE", "disabled")
    torch.backends.cudnn.benchmark = True
    results = [*inference(size, device, args.backend), *training(size, device, args.backend), *ddp(device)]
    for r in results:
        print(f"{r.name:<36} {r.value:10.3f} {r.unit:<9} {r.note}")
    name = torch.cuda.get_device_name(device) if device.type == "cuda" else platform.processor() or "cpu"
    report = {"device": name, "torch": torch.__version__, "size": size, "python": platform.python_version(),
              "results": [r.as_dict() for r in results]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(_finite(report), indent=1, allow_nan=False) + "\n")
    print(f"wrote {args.out}")
    return 0


def _finite(value: object) -> object:
    """`value` with every NaN replaced by None (JSON null), in nested dicts and lists."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return None if isinstance(value, float) and value != value else value


if __name__ == "__main__":
    sys.exit(main())
