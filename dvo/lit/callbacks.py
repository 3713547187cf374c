"""Callbacks: run results, the last checkpoint, and extra validations at other window lengths or ablations.

The two extra validations re-run the validation sequences after each validation with other settings
(window length; temporal or spatial attention switched off) and log one table per validation:
`val_seq_len/T{n}/{metric}` and `val_ablation/{mode}/{metric}` scalars plus a wandb table when wandb
logs the run.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import lightning as L
import torch
from lightning.pytorch.callbacks import RichModelSummary, RichProgressBar
from lightning.pytorch.loggers import WandbLogger
from lightning.pytorch.trainer.states import TrainerFn
from lightning.pytorch.utilities.exceptions import SIGTERMException
from lightning.pytorch.utilities.model_summary.model_summary import get_formatted_model_size, get_human_readable_count

from dvo.atomic import write_error
from dvo.errors import dvo_cause
from dvo.jsonfile import write_json
from dvo.lit.sequence_metrics import SequenceMetrics
from dvo.model.network import AdaptiveMemoryVO, Mode

if TYPE_CHECKING:
    from dvo.lit.vo_module import VOModule


def _split_metrics(trainer: L.Trainer, prefix: str) -> dict[str, float]:
    """The trainer's scalar metrics whose names start with `prefix` (`val/`, `test/`)."""
    out = {}
    for key, value in trainer.callback_metrics.items():
        if key.startswith(prefix) and isinstance(value, torch.Tensor) and value.numel() == 1:
            out[key] = value.item()
    return out


def fit_finished(trainer: L.Trainer) -> bool:
    """`fit` trained every step it was given (not interrupted, `max_steps` reached or not set)."""
    return not trainer.interrupted and (trainer.max_steps < 0 or trainer.global_step >= trainer.max_steps)


class LastCheckpoint(L.Callback):
    """`last.ckpt` every `every_n_steps` training steps, when training ends, and on Ctrl+C (atomic, via the
    trainer's checkpoint IO). A NaN loss raises before the step is counted, so the file always holds good
    weights.

    Ctrl+C during `fit` is deferred to the end of the running step: the checkpoint is saved there, at a step
    boundary (so the resumed run sees exactly the batches an uninterrupted one would), and then the
    interrupt goes on as Lightning handles it (exit status 1, `results.json` records `stopped`). A second
    Ctrl+C aborts at once. SIGTERM (a scheduler's preemption or requeue, `kill`) is saved the same way:
    Lightning notes the signal and stops after the step (`SIGTERMException`, exit status 143 from `dvo`).
    A SIGTERM that lands after this step's save point is saved when Lightning stops at the end of the step;
    under DDP (where the ranks agree on the step to stop at in `on_train_batch_end`) such a late one is not,
    and the relaunch redoes the steps since the last `every_n_steps` save.
    """

    def __init__(self, path: str | Path, every_n_steps: int) -> None:
        self.path, self.every_n_steps = Path(path), every_n_steps
        self._saved_step = -1
        self._active = self._interrupted = False
        self._previous_handler: Any = None

    def _save(self, trainer: L.Trainer) -> None:
        if trainer.global_step != self._saved_step:
            trainer.save_checkpoint(self.path, weights_only=False)
            self._saved_step = trainer.global_step

    def _on_sigint(self, signum: int, frame: Any) -> None:
        """Defers the first Ctrl+C of a running fit to the end of the step; otherwise Python's default."""
        if not self._active or self._interrupted:
            raise KeyboardInterrupt
        self._interrupted = True
        print(f"\ninterrupted: saving {self.path} at the end of this step (Ctrl+C again to abort)", file=sys.stderr,
              flush=True)

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._active, self._interrupted = True, False
        if threading.current_thread() is threading.main_thread():
            self._previous_handler = signal.signal(signal.SIGINT, self._on_sigint)

    def _stop_deferring(self) -> None:
        """Back to the handler fit started with. (Lightning's shutdown after an interrupt restores the handlers
        it found; if ours is among them it behaves as Python's default once `_active` is off.)"""
        self._active = False
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            self._previous_handler = None

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, *args: Any) -> None:
        if self.every_n_steps > 0 and trainer.global_step % self.every_n_steps == 0:
            self._save(trainer)
        if trainer.strategy.reduce_boolean_decision(self._interrupted or trainer.received_sigterm, all=False):
            self._save(trainer)
            self._stop_deferring()
            if self._interrupted:
                raise KeyboardInterrupt
            raise SIGTERMException

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._save(trainer)

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._stop_deferring()

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        # A SIGTERM that landed after this step's save point: Lightning raises at the end of the same step, a
        # step boundary, so the save is exact. One process only: under DDP the ranks may see the signal at
        # different steps, and a save (a collective) would wait for the others.
        if isinstance(exception, SIGTERMException) and trainer.world_size == 1:
            self._save(trainer)
        self._stop_deferring()


class StepProgressBar(RichProgressBar):
    """Lightning's rich progress bar, whose title reads "Epoch 1/-2" when training is limited by steps
    (`max_epochs` -1): this one says "Epoch 1 of max_steps 1500" then, and "Epoch 1/9" otherwise."""

    def _get_train_description(self, current_epoch: int) -> str:
        max_epochs, max_steps = self.trainer.max_epochs, self.trainer.max_steps
        if max_epochs is not None and max_epochs >= 0:
            description = f"Epoch {current_epoch}/{max_epochs - 1}"
        else:
            description = f"Epoch {current_epoch}" + (f" of max_steps {max_steps}" if max_steps > 0 else "")
        return f"{description:{len(self.validation_description)}}"


class ParameterSummary(RichModelSummary):
    """Lightning's rich model summary, without its FLOPs column and total when they read 0: Lightning counts FLOPs
    only on a module's `example_input_array`, which VOModule has none of (the size of its windows comes with the
    data), so they would say "Total FLOPs: 0" on every run."""

    @staticmethod
    def summarize(summary_data: list[tuple[str, list[str]]], total_parameters: int, trainable_parameters: int,
                  model_size: float, total_training_modes: dict[str, int], total_flops: int,
                  **summarize_kwargs: Any) -> None:
        """Prints the table of the modules and the totals (Lightning's `RichModelSummary.summarize`)."""
        from rich import get_console
        from rich.table import Table

        columns = [(name, cells) for name, cells in summary_data if total_flops or name != "FLOPs"]
        table = Table(header_style=summarize_kwargs.get("header_style", "bold magenta"))
        for name, _ in columns:
            table.add_column(name, style="dim" if name == " " else None,
                             justify="left" if name in (" ", "Name", "Type", "Mode") else "right")
        for row in zip(*(cells for _, cells in columns), strict=True):
            table.add_row(*row)
        totals = {"Trainable params": get_human_readable_count(trainable_parameters),
                  "Non-trainable params": get_human_readable_count(total_parameters - trainable_parameters),
                  "Total params": get_human_readable_count(total_parameters),
                  "Total estimated model params size (MB)": get_formatted_model_size(model_size),
                  "Modules in train mode": total_training_modes["train"],
                  "Modules in eval mode": total_training_modes["eval"]}
        if total_flops:
            totals["Total FLOPs"] = get_human_readable_count(total_flops)
        grid = Table.grid(expand=True)
        for label, value in totals.items():
            grid.add_row(f"[bold]{label}[/]: {value}")
        get_console().print(table)
        get_console().print(grid)


# The learning criterion of `time_to_accuracy`: both per-frame correlations on the validation sequences.
ACCURACY_KEYS = ("val/speed_corr", "val/yaw_corr")
ACCURACY_TARGET = 0.9


def _reason(exception: BaseException) -> str:
    """Why a fit stopped, in results.json: the line `dvo` prints for a user's mistake or a failed write (`cannot
    write PATH: no space left on device (N MiB free)`), else the exception's type and message."""
    if (error := dvo_cause(exception) or write_error(exception)) is not None:
        return str(error)
    return f"{type(exception).__name__}: {exception}".rstrip(": ")


class ResultsCallback(L.Callback):
    """Writes `results.json` in the run directory: `fit` (status, step, last validation values,
    `time_to_accuracy`) and `test` (the test values). Sweeps and `dvo tune` read it to know which runs are
    finished.

    `time_to_accuracy` is `{"step", "seconds"}` of the first validation during this launch of `fit` at which
    both `ACCURACY_KEYS` reached `ACCURACY_TARGET` (seconds of training since the launch, validations
    included), or null if none did.
    """

    def __init__(self) -> None:
        self._start = time.perf_counter()
        self._reached: dict[str, float] | None = None

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._start, self._reached = time.perf_counter(), None

    def _update(self, trainer: L.Trainer, key: str, values: Callable[[dict[str, Any]], dict[str, Any]]) -> None:
        """`results[key] = values(results[key] or {})` in `results.json` (rank 0): one read, one atomic write."""
        if not trainer.is_global_zero:
            return
        path = Path(trainer.default_root_dir) / "results.json"
        results = json.loads(path.read_text()) if path.is_file() else {}
        results[key] = values(results.get(key, {}))
        write_json(path, results)

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        finished = fit_finished(trainer)

        def values(previous: dict[str, Any]) -> dict[str, Any]:
            # A relaunch of a finished run validates nothing: it keeps what the earlier launches measured.
            return {"status": "finished" if finished else "stopped", "global_step": trainer.global_step,
                    "val": _split_metrics(trainer, "val/") or previous.get("val", {}),
                    "time_to_accuracy": self._reached or previous.get("time_to_accuracy")}

        self._update(trainer, "fit", values)

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        """An interrupted (Ctrl+C, SIGTERM) or failed `fit` says so in `results.json`, keeping what was measured."""
        if trainer.state.fn != TrainerFn.FITTING:
            return
        stopped = isinstance(exception, (KeyboardInterrupt, SystemExit))

        def values(previous: dict[str, Any]) -> dict[str, Any]:
            return {**previous, "status": "stopped" if stopped else "failed", "global_step": trainer.global_step,
                    "val": _split_metrics(trainer, "val/") or previous.get("val", {}),
                    "reason": _reason(exception)}

        self._update(trainer, "fit", values)

    def on_test_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._update(trainer, "test", lambda _: _split_metrics(trainer, "test/"))

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.state.fn == TrainerFn.VALIDATING:  # `dvo validate`, not the validations during fit
            self._update(trainer, "validate", lambda _: _split_metrics(trainer, "val/"))
        elif trainer.state.fn == TrainerFn.FITTING and self._reached is None and not trainer.sanity_checking:
            values = _split_metrics(trainer, "val/")
            if all(values.get(k, -math.inf) >= ACCURACY_TARGET for k in ACCURACY_KEYS):
                self._reached = {"step": trainer.global_step, "seconds": round(time.perf_counter() - self._start, 1)}


@contextmanager
def ablated(network: AdaptiveMemoryVO, mode: str) -> Iterator[None]:
    """Temporarily evaluate a `full` network as `no_temporal` or `no_spatial` (or `full`)."""
    if network.mode is not Mode.FULL:
        raise ValueError(f"attention ablation needs a network in 'full' mode, got {network.mode.value!r}")
    refining = network.refining
    saved = refining.temporal, refining.spatial
    refining.temporal = mode != Mode.NO_TEMPORAL.value
    refining.spatial = mode != Mode.NO_SPATIAL.value
    try:
        yield
    finally:
        refining.temporal, refining.spatial = saved


@torch.no_grad()
def evaluate_sequences(
    module: VOModule,
    dataloaders: Iterable[Any] | Any,
    seq_len: int | None = None,
    ablation: str | None = None,
) -> dict[str, float]:
    """Metrics of `module.predict_sequence` over every sequence of `dataloaders` (one sequence a batch).

    Args:
        module: a `VOModule`.
        dataloaders: a loader of whole sequences, or a list of them (`trainer.val_dataloaders`).
        seq_len: window length of the sliding-window inference (default: the module's `eval_seq_len`).
        ablation: evaluate a `full` network as "no_temporal" / "no_spatial" (see `ablated`).
    """
    loaders = dataloaders if isinstance(dataloaders, list | tuple) else [dataloaders]
    metrics = SequenceMetrics().to(module.device)
    with ablated(module.network, ablation) if ablation else nullcontext():
        for index, loader in enumerate(loaders):
            for batch in loader:
                batch = module.transfer_batch_to_device(batch, module.device, index)
                batch = module.on_after_batch_transfer(batch, index)
                est = module.predict_sequence(batch["images"][0], seq_len, batch["dataset"][0])
                gt, stamps = batch["poses"][0], batch["timestamps"][0]
                metrics.update(est, gt, stamps, batch["sequence"][0], batch["dataset"][0])
    return metrics.compute()


class _ExtraValidation(L.Callback):
    """Evaluates the validation sequences under several settings after each validation epoch."""

    table_name = ""

    def settings(self, pl_module: L.LightningModule) -> list[tuple[str, dict[str, Any]]]:
        raise NotImplementedError

    def on_validation_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking:
            return
        rows = []
        for label, options in self.settings(pl_module):
            metrics = evaluate_sequences(cast("VOModule", pl_module), trainer.val_dataloaders, **options)
            rows.append((label, metrics))
            pl_module.log_dict({f"{self.table_name}/{label}/{k}": v for k, v in metrics.items()}, sync_dist=False)
        columns = sorted({k for _, m in rows for k in m})
        for logger in trainer.loggers:
            if isinstance(logger, WandbLogger):
                data = [[label, *(m.get(c, math.nan) for c in columns)] for label, m in rows]
                logger.log_table(key=self.table_name, columns=["setting", *columns], data=data)


class SeqLenValidation(_ExtraValidation):
    """Validation at several window lengths (paper: 5, 7, 9, 11 frames)."""

    table_name = "val_seq_len"

    def __init__(self, lengths: list[int] | None = None) -> None:
        self.lengths = list(lengths or [5, 7, 9, 11])

    def settings(self, pl_module: L.LightningModule) -> list[tuple[str, dict[str, Any]]]:
        return [(f"T{n}", {"seq_len": n}) for n in self.lengths]


class AttentionAblationValidation(_ExtraValidation):
    """Validation of a `full` network with temporal or spatial attention switched off."""

    table_name = "val_ablation"

    def settings(self, pl_module: L.LightningModule) -> list[tuple[str, dict[str, Any]]]:
        return [(m.value, {"ablation": m.value}) for m in (Mode.NO_TEMPORAL, Mode.NO_SPATIAL, Mode.FULL)]
