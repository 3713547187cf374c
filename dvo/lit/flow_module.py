"""FlowNetS pretraining on FlyingChairs: multi-scale EPE loss, full-resolution EPE metric.

A VO run loads the pretrained encoder with `--model.init_args.network.init_args.encoder_weights
runs/<name>/checkpoints/last.ckpt` (`dvo.model.encoder.load_flownet_weights` reads our checkpoints).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import lightning as L
import torch

from dvo.lit.optim import OptimConfig
from dvo.metrics.flow import FlowEPE
from dvo.model.flownet import FlowNetS
from dvo.model.losses import multiscale_epe

if TYPE_CHECKING:
    from lightning.pytorch.utilities.types import OptimizerLRSchedulerConfig


def _pairs(images: torch.Tensor) -> torch.Tensor:
    """uint8 (B, 2, 3, H, W) -> float (B, 6, H, W) in [0, 1]."""
    return (images.float() / 255.0).flatten(1, 2)


class FlowModule(L.LightningModule):
    """Pretraining of FlowNetS (the encoder and its flow decoder).

    Args:
        network: the FlowNetS (injected; `dvo.model.flownet.FlowNetS`).
        lr, betas, weight_decay, decay_every, decay: Adam and its step schedule (`OptimConfig`).
    """

    def __init__(
        self,
        network: FlowNetS,
        lr: float = 1e-4,
        betas: tuple[float, float] = (0.9, 0.999),
        weight_decay: float = 4e-4,
        decay_every: int = 100_000,
        decay: float = 0.5,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()  # with the network's class_path config, for load_from_checkpoint
        self.network = network
        self.optim = OptimConfig(lr, betas, weight_decay, decay_every, decay)
        self.val_epe = FlowEPE()

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        flows = self.network(_pairs(batch["images"]))
        loss = multiscale_epe(flows, batch["flow"], div_flow=self.network.div_flow)
        self.log("train/loss", loss, prog_bar=True, batch_size=batch["images"].shape[0])
        return loss

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self.val_epe.update(self.network.flow(_pairs(batch["images"])), batch["flow"])
        self.log("val/epe", self.val_epe, prog_bar=True, batch_size=batch["images"].shape[0])

    def configure_optimizers(self) -> OptimizerLRSchedulerConfig:
        return self.optim.build([{"params": list(self.parameters())}], self.trainer.max_steps)
