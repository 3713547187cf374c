"""Training loop: steps/s of `dvo fit`'s Lightning loop against a plain PyTorch loop, and the data wait.

Both loops train the demo preset (`conf/demo.yaml`: `VOModule`, network width 0.125, 64x192 images,
11-frame windows, batch 8) from the same initial weights, with the optimiser and schedule of
`VOModule.configure_optimizers` and the same device-side augmentation, on the same pre-collated batches
(drawn once from the real `SyntheticDataModule`). The Lightning trainer is the one `dvo fit` builds
(`DvoCLI`: CSV logger, `last.ckpt` every 200 steps, none of which falls in the timed steps, best.ckpt,
results.json, atomic checkpoint IO), with validation, wandb, the progress bar and the model summary off.
Each repeat times `STEPS` steps after `WARMUP` steps, in a fresh trainer, the two loops alternating which
goes first; medians over `REPEATS`, the overhead as the median of the per-repeat time ratios.
`torch.set_num_threads(1)` for both loops, so that the comparison holds on shared cores.

The data wait is measured in one more Lightning fit with the real train DataLoader (frame cache, 0
workers): the time the loop spends in `next()` of the loader over the step time. The gap from
`on_train_batch_end` to the next `on_train_batch_start` is reported too; it holds the data wait plus the
augmentation of `on_after_batch_transfer` and Lightning's bookkeeping between steps.
"""

from __future__ import annotations

import copy
import statistics
import tempfile
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import lightning as L
import torch
from torch.utils.data import DataLoader

from benchmarks.common import Result
from dvo.lit.cli import CLI_OPTIONS, DvoCLI
from dvo.lit.vo_module import VOModule, fit_statistics

SUITE = "train"
ROOT = Path(__file__).resolve().parents[1]
WARMUP, STEPS, REPEATS = 3, 15, 5
OVERHEAD_TARGET = 0.05


class _Built(DvoCLI):
    """The trainer, model and datamodule of `dvo fit`, built but not run."""

    def _run_subcommand(self, subcommand: str) -> None:
        return None


class StepClock(L.Callback):
    """`time.perf_counter()` at every `on_train_batch_start` and `on_train_batch_end`."""

    def __init__(self) -> None:
        self.starts: list[float] = []
        self.ends: list[float] = []

    def on_train_batch_start(self, *args: Any) -> None:
        self.starts.append(time.perf_counter())

    def on_train_batch_end(self, *args: Any) -> None:
        self.ends.append(time.perf_counter())


class TimedLoader:
    """Iterates `loader`, recording how long each batch took to come out of it."""

    def __init__(self, loader: DataLoader) -> None:
        self.loader = loader
        self.seconds: list[float] = []

    def __len__(self) -> int:
        return len(self.loader)

    def __iter__(self) -> Iterator[Any]:
        iterator = iter(self.loader)
        while True:
            start = time.perf_counter()
            batch = next(iterator, None)
            if batch is None:
                return
            self.seconds.append(time.perf_counter() - start)
            yield batch


def _build(runs_dir: Path, name: str, held: ExitStack, extra: Sequence[str] = ()) -> _Built:
    """`dvo fit`'s CLI of run `name` with the options `extra` after the bench's own, built; `held` holds the
    run's lock."""
    args = [
        "fit", "--config", str(ROOT / "conf" / "demo.yaml"), "--runs_dir", str(runs_dir), "--name", name,
        "--wandb", "false", "--data.init_args.root", str(ROOT / "data" / "synthetic"),
        "--data.init_args.cache_dir", str(ROOT / "data" / "cache"), "--trainer.max_steps", str(WARMUP + STEPS),
        "--trainer.limit_val_batches", "0", "--trainer.enable_progress_bar", "false",
        "--trainer.enable_model_summary", "false", *extra,
    ]  # fmt: skip
    return _Built(**CLI_OPTIONS, args=args, held=held)


def _timed_span(ends: list[float], warmup: int = WARMUP, steps: int = STEPS) -> float:
    """Seconds of the `steps` steps after the `warmup` ones, from the step end times."""
    return ends[warmup + steps - 1] - ends[warmup - 1]


def _lightning(cli: _Built, loader: Iterable[Any]) -> StepClock:
    """`cli`'s fit on `loader` (the target statistics fitted first on the datamodule's training split, as `dvo fit`
    fits them), timed."""
    fit_statistics(cli.model.network.stats, cli.datamodule.sequences("train"), getattr(cli.datamodule, "skips", [1]))
    clock = StepClock()
    cli.trainer.callbacks.append(clock)
    cli.trainer.fit(cli.model, train_dataloaders=loader)
    return clock


def _plain(module: VOModule, loader: Iterable[Any], trainer: L.Trainer) -> float:
    """Seconds of the timed steps of a plain loop: augmentation, losses, backward, Adam, schedule (`trainer`: the
    one whose step budget the schedule reads; it runs nothing here)."""
    module.trainer = trainer
    optim = module.configure_optimizers()
    optimizer, schedule = optim["optimizer"], optim["lr_scheduler"]["scheduler"]
    module.train()
    ends = []
    for step, batch in enumerate(loader):
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(step)
            batch = module.augmentation(batch, train=True)
        loss = module.model_step(batch)[0]["total"]
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        schedule.step()
        ends.append(time.perf_counter())
    return _timed_span(ends)


def run() -> list[Result]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory() as tmp, ExitStack() as held:
            return _run(Path(tmp), held)
    finally:
        torch.set_num_threads(threads)


def _run(runs_dir: Path, held: ExitStack) -> list[Result]:
    cli = _build(runs_dir, "data-wait", held)
    cli.datamodule.prepare_data()
    iterator = iter(cli.datamodule.train_dataloader())
    batches = [next(iterator) for _ in range(WARMUP + STEPS)]
    loader = DataLoader(batches, batch_size=None)  # the same pre-collated batches for both loops

    lightning, plain = [], []
    for repeat in range(REPEATS):
        built = _build(runs_dir, f"lightning-{repeat}", held)
        module = copy.deepcopy(built.model)
        if repeat % 2:
            plain.append(_plain(module, loader, built.trainer))
        lightning.append(_timed_span(_lightning(built, loader).ends))
        if not repeat % 2:
            plain.append(_plain(module, loader, built.trainer))
    t_lightning, t_plain = statistics.median(lightning), statistics.median(plain)
    ratios = [a / b for a, b in zip(lightning, plain, strict=True)]  # paired: each repeat under the same load
    overhead = statistics.median(ratios) - 1

    real = TimedLoader(cli.datamodule.train_dataloader())
    clock = _lightning(cli, real)
    gaps = [clock.starts[i] - clock.ends[i - 1] for i in range(WARMUP, WARMUP + STEPS)]
    span = _timed_span(clock.ends)
    wait = statistics.median(real.seconds[WARMUP:]) * STEPS  # Lightning fetches one batch ahead

    common = f"demo preset (width 0.125, 64x192, T 11, batch 8), 1 thread, {STEPS} steps after {WARMUP}"
    note = f"{common}, median of {REPEATS}"
    return [
        Result(SUITE, "lightning loop", STEPS / t_lightning, "steps/s", f"dvo fit's Trainer, validation off; {note}",
               {"seconds": lightning}),
        Result(SUITE, "plain pytorch loop", STEPS / t_plain, "steps/s", f"same model, batches, optimiser; {note}",
               {"seconds": plain}),
        Result(SUITE, "lightning overhead", 100 * overhead, "%",
               f"median of the per-repeat time ratios - 1, target < {100 * OVERHEAD_TARGET:g} %; {note}",
               {"ratios": ratios}),
        Result(SUITE, "lightning loop, real DataLoader", STEPS / span, "steps/s",
               f"frame cache, 0 workers; {common}"),
        Result(SUITE, "data wait fraction", wait / span, "ratio",
               "median next() of the real train DataLoader in the loop / step time; frame cache, 0 workers"),
        Result(SUITE, "between-step gap fraction", sum(gaps) / span, "ratio",
               "on_train_batch_end -> next on_train_batch_start (data wait + augmentation + bookkeeping) / step"),
    ]
