"""Optimisers and learning-rate schedules of the VO module.

The paper's recipe (Sec. 4.1): Adam (betas 0.9, 0.99), weight decay 4e-4 coupled into the gradient,
learning rate 1e-4 halved every 60,000 iterations (`optimizer: adam`, `schedule: step`). The recipe that
learns at CPU budgets (docs/model.md): AdamW (decoupled decay: the coupled L2 term inside Adam shrank the
encoder's weights to ~1 % of their initial norm), a linear warm-up, and a cosine decay to
`min_lr_ratio * lr` at `max_steps`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, cast

import torch

from dvo.errors import ConfigError

if TYPE_CHECKING:
    from lightning.pytorch.utilities.types import OptimizerLRSchedulerConfig


class Optimizer(str, Enum):
    ADAM = "adam"  # weight decay added to the gradient (the paper's)
    ADAMW = "adamw"  # decoupled weight decay


class Schedule(str, Enum):
    STEP = "step"  # multiply by `decay` every `decay_every` steps (the paper's)
    COSINE = "cosine"  # cosine from lr to min_lr_ratio * lr over the run's steps


@dataclass
class OptimConfig:
    """The optimiser, its schedule and the warm-up.

    Attributes:
        lr: peak learning rate.
        betas: Adam's betas.
        weight_decay: weight decay (coupled for `adam`, decoupled for `adamw`).
        decay_every, decay: the `step` schedule.
        optimizer: "adam" | "adamw".
        schedule: "step" | "cosine".
        warmup_steps: linear warm-up from 0 over these steps.
        min_lr_ratio: the `cosine` schedule's final learning rate, as a share of `lr`.
    """

    lr: float = 1e-4
    betas: tuple[float, float] = (0.9, 0.99)
    weight_decay: float = 4e-4
    decay_every: int = 60_000
    decay: float = 0.5
    optimizer: str = "adam"
    schedule: str = "step"
    warmup_steps: int = 0
    min_lr_ratio: float = 0.0

    def __post_init__(self) -> None:
        for enum, value, name in ((Optimizer, self.optimizer, "optimizer"), (Schedule, self.schedule, "schedule")):
            if value not in {e.value for e in enum}:
                raise ConfigError(f"{name} must be one of {[e.value for e in enum]}, got {value!r}")
        if self.lr <= 0 or self.warmup_steps < 0 or not 0 <= self.min_lr_ratio <= 1:
            raise ConfigError(f"need lr > 0, warmup_steps >= 0 and 0 <= min_lr_ratio <= 1, got lr={self.lr}, "
                              f"warmup_steps={self.warmup_steps}, min_lr_ratio={self.min_lr_ratio}")

    def factor(self, step: int, total_steps: int) -> float:
        """The learning rate at `step` as a share of `lr` (`total_steps`: the run's, for `cosine`)."""
        warmup = min(1.0, (step + 1) / self.warmup_steps) if self.warmup_steps else 1.0
        if Schedule(self.schedule) is Schedule.STEP:
            return warmup * self.decay ** (step // self.decay_every)
        span = max(1, total_steps - self.warmup_steps)
        progress = min(1.0, max(0, step - self.warmup_steps) / span)
        cosine = self.min_lr_ratio + (1 - self.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * progress))
        return warmup * cosine

    def build(self, groups: Iterable[dict[str, Any]], total_steps: int) -> OptimizerLRSchedulerConfig:
        """`configure_optimizers` output: the optimiser over parameter `groups` (each may carry an `lr_scale`
        on `lr`) and a per-step LambdaLR."""
        groups = [{**g, "lr": self.lr * g.pop("lr_scale", 1.0)} for g in map(dict, groups)]
        kind = torch.optim.AdamW if Optimizer(self.optimizer) is Optimizer.ADAMW else torch.optim.Adam
        betas = cast("tuple[float, float]", tuple(self.betas))  # a list where the config came from YAML
        optimizer = kind(groups, lr=self.lr, betas=betas, weight_decay=self.weight_decay)
        schedule = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda step: self.factor(step, total_steps))
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": schedule, "interval": "step"}}
