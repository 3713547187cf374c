"""Absolute trajectory error (ATE) as a DDP-safe torchmetrics `Metric`; the formulas are `dvo.core.ate`."""

from __future__ import annotations

import torch

from dvo.core.align import AlignMode
from dvo.core.ate import ate_errors, ate_report
from dvo.metrics.sequences import SequenceMetric, to_numpy


class AbsoluteTrajectoryError(SequenceMetric):
    """ATE RMSE (m) after alignment, pooled over sequences and per sequence.

    `update(est, gt, sequence)` takes associated positions (N, 3) or poses (N, 4, 4) of one
    sequence, aligned on their own. `compute()` returns the pooled `ate` (RMSE over all positions),
    `n_positions`, `per_sequence` (`ate`, `n_positions`, and `scale` for `sim3` / `scale`), and the
    `average` of the per-sequence values (`dvo.core.ate.ate_report`).

    Args:
        align: alignment of each sequence before the errors.
    """

    ROWS = ("error",)
    UPDATES = ("scale",)

    def __init__(self, align: AlignMode | str = AlignMode.SE3, **kwargs) -> None:
        super().__init__(**kwargs)
        self.align = AlignMode(align)

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "") -> None:
        errors, alignment = ate_errors(to_numpy(est), to_numpy(gt), self.align)
        self._append(sequence, {"error": errors}, scale=alignment.s)

    def compute(self) -> dict:
        data = self._by_sequence()
        errors = {name: rows["error"] for name, (rows, _) in data.items()}
        with_scale = self.align in (AlignMode.SIM3, AlignMode.SCALE)
        return ate_report(errors, {name: values["scale"] for name, (_, values) in data.items()} if with_scale else None)
