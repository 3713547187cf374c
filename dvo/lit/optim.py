"""The paper's optimiser: Adam (betas 0.9, 0.99), weight decay 4e-4, learning rate halved every 60k steps."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import torch


@dataclass
class OptimConfig:
    """Adam with a step schedule (Section 4.1: lr 1e-4 halved every 60,000 iterations)."""

    lr: float = 1e-4
    betas: tuple[float, float] = (0.9, 0.99)
    weight_decay: float = 4e-4
    decay_every: int = 60_000
    decay: float = 0.5

    def build(self, parameters: Iterable[torch.nn.Parameter]) -> dict[str, Any]:
        """`configure_optimizers` output: Adam and a per-step StepLR."""
        optimizer = torch.optim.Adam(parameters, lr=self.lr, betas=tuple(self.betas), weight_decay=self.weight_decay)
        schedule = torch.optim.lr_scheduler.StepLR(optimizer, step_size=self.decay_every, gamma=self.decay)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": schedule, "interval": "step"}}
