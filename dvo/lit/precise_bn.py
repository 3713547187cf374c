"""Precise BatchNorm statistics of a trained `VOModule`: recomputed over many of its own training batches with the
weights fixed (`dvo.model.batchnorm`), flip-balanced where the run trained with flips, at the end of `dvo fit`
(`--precise_bn_batches N`, `PreciseBatchNorm`) or afterwards (`study/scripts/precise_bn.py`).

Flip-balanced: each batch is used as it is augmented and mirrored (`flip_window`). With plain batches the share of
mirrored windows among them biases the predicted yaw rate, and the recomputed statistics depend on the draw
(study/notebook.md, "BatchNorm statistics: where the checkpoint noise comes from").
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import lightning as L
import torch

from dvo.data.augment import flip_window
from dvo.lit.callbacks import fit_finished
from dvo.model.batchnorm import batchnorm_layers, recalibrate_batchnorm

if TYPE_CHECKING:
    from dvo.lit.vo_module import VOModule


def calibration_batches(module: VOModule, loader: Iterable[dict[str, Any]], mirror: bool) -> Iterator[dict[str, Any]]:
    """The training batches of `loader` on `module`'s device, augmented as in training; with `mirror`, each one as
    it is and then mirrored (images (B,T,3,H,W) and their poses, as `flip_window`)."""
    for batch in loader:
        batch = module.augmentation(module.transfer_batch_to_device(batch, module.device, 0), train=True)
        yield batch
        if mirror:
            images = batch["images"]
            yield flip_window(batch, torch.ones(images.shape[0], dtype=torch.bool, device=images.device))


def recalibrate(module: VOModule, loader: Iterable[dict[str, Any]], batches: int, mirror: bool | None = None,
                seed: int = 0) -> int:
    """Recompute the BatchNorm statistics of `module.network` over the first `batches` batches of `loader` (each
    also mirrored when `mirror`; None: where the module's augmentation flips), the augmentation drawn from `seed`
    without touching the caller's random state. Returns the number of forward passes averaged."""
    if mirror is None:
        mirror = module.augmentation.flip_p > 0
    devices = [module.device] if module.device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        chosen = calibration_batches(module, itertools.islice(loader, batches), mirror)
        return recalibrate_batchnorm(module.network, module.model_step, chosen)


# The final checkpoint of a run with its running BatchNorm statistics, beside the recomputed `last.ckpt`.
RUNNING_BN_NAME = "running_bn.ckpt"


class PreciseBatchNorm(L.Callback):
    """When `fit` has trained all its steps: the network's BatchNorm statistics recomputed over the first
    `batches` training batches (`recalibrate`, flip-balanced where the run flips), averaged over the ranks, and
    `last` written again with them, so `dvo test` of the run reads them. The checkpoint as trained, with the
    running statistics, is kept beside it as `running_bn.ckpt`; validations during training, and `best.ckpt`,
    keep the running statistics.

    Done once per run: the checkpoint records the step it was done at and over how many batches, so a relaunch
    of a finished run does not redo it (with another `batches` it does, from the same weights, and
    `running_bn.ckpt` stays as trained), and a run stopped before it (or during it) does it on the relaunch.

    Args:
        last: the run's `last.ckpt`.
        batches: training batches to average over (each also mirrored where the run flips).
    """

    def __init__(self, last: str, batches: int) -> None:
        self.last, self.batches = last, int(batches)  # a plain int: checkpoints are read weights-only
        self._done_at, self._done_with = -1, 0  # the step it was last done at, and over how many batches

    def state_dict(self) -> dict[str, Any]:
        return {"done_at": self._done_at, "batches": self._done_with}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self._done_at, self._done_with = state_dict["done_at"], state_dict["batches"]

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._recalibrate(trainer, pl_module)

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        """A relaunch of a run that finished training but was stopped before its recalibration was saved
        (Lightning skips `on_train_end` when no step is left)."""
        self._recalibrate(trainer, pl_module)

    def _recalibrate(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        done_here = self._done_at == trainer.global_step
        if not fit_finished(trainer) or (done_here and self._done_with == self.batches):
            return
        if not done_here:  # the weights still hold the running statistics (else they are in running_bn.ckpt)
            trainer.save_checkpoint(Path(self.last).with_name(RUNNING_BN_NAME), weights_only=False)
        loader = trainer.datamodule.train_dataloader()  # type: ignore[attr-defined]  # set by Lightning
        recalibrate(pl_module, loader, self.batches, seed=torch.initial_seed())  # type: ignore[arg-type]
        if trainer.world_size > 1:  # each rank's own shard of the training windows
            for layer in batchnorm_layers(pl_module):
                for name in ("running_mean", "running_var"):
                    buffer = getattr(layer, name)
                    buffer.copy_(trainer.strategy.reduce(buffer.clone(), reduce_op="mean"))
        self._done_at, self._done_with = trainer.global_step, self.batches
        trainer.save_checkpoint(self.last, weights_only=False)
