"""Training below float32: `dvo fit --trainer.precision bf16-mixed` against `32-true` on this CPU.

Speed: the training step of `dvo fit`'s Lightning loop (`bench_train`'s trainer: the demo preset, validation,
wandb and the progress bar off) at two sizes, from the same initial weights on the same pre-collated batches, the
two precisions alternating which goes first in each repeat; steps/s as medians, the speed-up as the median of the
per-repeat ratios.

* `demo`: the demo preset's step (width 1/8, 64x192, T = 11) at batch 4 (the preset trains 8 a batch), 1 thread.
* `paper`: the paper's network width (1) at 192x640 on the demo's frames resized, T = 3, batch 2 (the heads'
  batch norm needs two), every thread (a T = 11, batch 2 step takes 2 minutes on 1 thread here: too long to
  repeat).

Accuracy after equal steps: the shipped demo network (`weights/kitti-synthetic.ckpt`) trained on for
`TUNE_STEPS` more steps of the demo's training split at `TUNE_LR` in each precision (the same batches, seed 0),
then tested on the demo's held-out sequences 40-43 (`trainer.test`: t_rel, speed and yaw-rate correlation).
bf16-mixed runs the encoder, ConvLSTMs, attention and heads under `torch.autocast(bfloat16)`; the SE(3) maps, the
losses and the optimiser stay float32 (`dvo.model.network`, `VOModule.model_step`). The CPU's bfloat16 support
is stated with the figures (`dvo.export.precision`: native with AVX512_BF16 or AMX, else emulated).
"""

from __future__ import annotations

import statistics
import tempfile
from collections.abc import Iterable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch.utils.data import DataLoader

from benchmarks.bench_train import ROOT, _build, _lightning, _timed_span
from benchmarks.common import Result
from dvo.export.precision import BF16_FLAGS, cpu_flags

SUITE = "train-precision"
PRECISIONS = ("32-true", "bf16-mixed")
# size -> (network width, (H, W) or None for the demo's, T, batch, warm-up steps, timed steps, repeats, threads)
SIZES: dict[str, tuple[float, tuple[int, int] | None, int, int, int, int, int, int | None]] = {
    "demo": (0.125, None, 11, 4, 3, 15, 5, 1),
    "paper": (1.0, (192, 640), 3, 2, 1, 2, 2, None),
}
WEIGHTS = ROOT / "weights" / "kitti-synthetic.ckpt"
TUNE_STEPS = 60
TUNE_LR = 1e-4  # a tenth of the demo's: at its full rate 60 steps un-train the network (t_rel 7.5 -> 24 %, both)
FIGURES = ("t_rel", "speed_corr", "yaw_corr")


def _batches(cli: Any, count: int, frames: int, batch: int, size: tuple[int, int] | None) -> list[dict[str, Any]]:
    """`count` batches of the demo's train loader, cut to windows of `frames` and `batch` windows, the images
    resized to `size` (bilinear; the poses are the windows' own: the step's cost does not depend on them)."""
    iterator = iter(cli.datamodule.train_dataloader())
    out = []
    for _ in range(count):
        b = {key: value[:batch] if torch.is_tensor(value) or isinstance(value, list) else value
             for key, value in next(iterator).items()}
        b.update({key: b[key][:, :length] for key, length in
                  (("images", frames), ("poses", frames), ("rel_poses", frames - 1))})
        if size is not None:
            images: torch.Tensor = b["images"]
            resized = F.interpolate(images.flatten(0, 1).float(), size=size, mode="bilinear", align_corners=False)
            b["images"] = resized.to(images.dtype).unflatten(0, images.shape[:2])
            if "intrinsics" in b:  # the camera of the resized frames
                scale = torch.tensor([size[1] / images.shape[-1], size[0] / images.shape[-2], 1.0])
                b["intrinsics"] = b["intrinsics"] * scale.to(b["intrinsics"].dtype)[:, None]
        out.append(b)
    return out


def _options(precision: str, width: float, frames: int, steps: int) -> list[str]:
    return ["--trainer.precision", precision, "--model.init_args.network.init_args.width", str(width),
            "--data.init_args.seq_len", str(frames), "--trainer.max_steps", str(steps)]


def _speed(runs_dir: Path, held: ExitStack, name: str) -> list[Result]:
    width, size, frames, batch, warmup, steps, repeats, threads = SIZES[name]
    previous = torch.get_num_threads()
    torch.set_num_threads(threads or previous)
    try:
        cli = _build(runs_dir, f"{name}-data", held, _options(PRECISIONS[0], width, frames, warmup + steps))
        cli.datamodule.prepare_data()
        loader: Iterable[Any] = DataLoader(_batches(cli, warmup + steps, frames, batch, size), batch_size=None)
        seconds: dict[str, list[float]] = {p: [] for p in PRECISIONS}
        for repeat in range(repeats):
            order = PRECISIONS if repeat % 2 == 0 else PRECISIONS[::-1]
            for precision in order:
                built = _build(runs_dir, f"{name}-{precision}-{repeat}", held,
                               _options(precision, width, frames, warmup + steps))
                seconds[precision].append(_timed_span(_lightning(built, loader).ends, warmup, steps))
    finally:
        torch.set_num_threads(previous)
    H, W = size or (64, 192)
    note = (f"width {width:g}, {H}x{W}, T {frames}, batch {batch}, {threads or previous} thread(s), {steps} steps "
            f"after {warmup}, median of {repeats}; {_bf16_support()}")
    ratios = [a / b for a, b in zip(seconds["32-true"], seconds["bf16-mixed"], strict=True)]
    results = [Result(SUITE, f"{name} {p}", steps / statistics.median(s), "steps/s", note, {"seconds": s})
               for p, s in seconds.items()]
    results.append(Result(SUITE, f"{name} bf16-mixed / 32-true speed", statistics.median(ratios), "ratio",
                          f"median of the per-repeat time ratios; {note}", {"ratios": ratios}))
    return results


def _accuracy(runs_dir: Path, held: ExitStack) -> list[Result]:
    if not WEIGHTS.is_file():
        print(f"{SUITE} accuracy: skipped ({WEIGHTS} missing)")
        return []
    width, _, frames, _, _, _, _, _ = SIZES["demo"]
    figures: dict[str, dict[str, float]] = {}
    for precision in PRECISIONS:  # each build seeds 0: the same batches, in the same order, the same augmentation
        cli = _build(runs_dir, f"tune-{precision}", held,
                     [*_options(precision, width, frames, TUNE_STEPS), "--model.init_args.init_from", str(WEIGHTS),
                      "--model.init_args.lr", str(TUNE_LR)])
        cli.trainer.fit(cli.model, datamodule=cli.datamodule)
        tested = cli.trainer.test(cli.model, datamodule=cli.datamodule, verbose=False)[0]
        figures[precision] = {key: float(tested[f"test/{key}"]) for key in FIGURES}
    note = (f"{WEIGHTS.name} trained on {TUNE_STEPS} steps of the demo's training split at lr {TUNE_LR:g} (the same "
            "batches, seed 0), "
            "then tested on its held-out sequences; " + _bf16_support())
    units = {"t_rel": "%", "speed_corr": "corr", "yaw_corr": "corr"}
    return [Result(SUITE, f"demo {precision} after {TUNE_STEPS} steps {key}", value, units[key], note)
            for precision, values in figures.items() for key, value in values.items()]


def _bf16_support() -> str:
    native = sorted(set(BF16_FLAGS) & cpu_flags())
    return f"native bfloat16 ({', '.join(native)})" if native else "bfloat16 emulated by oneDNN"


def run() -> list[Result]:
    with tempfile.TemporaryDirectory() as tmp, ExitStack() as held:
        runs_dir = Path(tmp)
        return [*_speed(runs_dir, held, "demo"), *_speed(runs_dir, held, "paper"), *_accuracy(runs_dir, held)]
