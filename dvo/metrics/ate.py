"""Absolute trajectory error (ATE): RMSE of positions after alignment, as `evaluate_ate.py`.

`e_i = ||s R p_i + t - q_i||` with `(s, R, t)` from Umeyama's method on the associated positions
(`se3` as the TUM tool, `sim3` with the scale for monocular estimates, `scale` only, or `none`).
"""

from __future__ import annotations

import math

import torch

from dvo.geometry import Alignment, AlignMode, umeyama
from dvo.metrics.sequences import SequenceMetric, average


def rmse(x: torch.Tensor) -> float:
    """`sqrt(mean(x^2))` of a (N,) tensor; nan when empty."""
    return float(torch.sqrt((x * x).mean())) if len(x) else math.nan


def _positions(x: torch.Tensor) -> torch.Tensor:
    """(N, 3) positions of (N, 3) positions or (N, 4, 4) poses."""
    return x[:, :3, 3] if x.shape[-2:] == (4, 4) else x


def ate_errors(
    est: torch.Tensor, gt: torch.Tensor, align: AlignMode | str = AlignMode.SE3
) -> tuple[torch.Tensor, Alignment]:
    """Position errors after aligning the estimate onto the ground truth.

    Args:
        est: (N, 3) estimated positions or (N, 4, 4) poses, associated with
        gt: (N, 3) ground-truth positions or (N, 4, 4) poses.
        align: `none`, `se3`, `sim3` or `scale`.

    Returns:
        (N,) errors in metres, and the `Alignment` (estimate -> ground truth).
    """
    p, q = _positions(est).double(), _positions(gt).double()
    alignment = umeyama(p, q, align)
    return (alignment.apply_points(p) - q).norm(dim=-1), alignment


class AbsoluteTrajectoryError(SequenceMetric):
    """ATE RMSE (m) after alignment, pooled over sequences and per sequence.

    `update(est, gt, sequence)` takes associated positions (N, 3) or poses (N, 4, 4) of one
    sequence, aligned on their own. `compute()` returns the pooled `ate` (RMSE over all positions),
    `n_positions`, `per_sequence` (`ate`, `n_positions`, and `scale` for `sim3` / `scale`), and the
    `average` of the per-sequence values.

    Args:
        align: alignment of each sequence before the errors.
    """

    ROWS = ("error",)
    UPDATES = ("scale",)

    def __init__(self, align: AlignMode | str = AlignMode.SE3, **kwargs) -> None:
        super().__init__(**kwargs)
        self.align = AlignMode(align)

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "") -> None:
        errors, alignment = ate_errors(est, gt, self.align)
        self._append(sequence, {"error": errors}, scale=float(alignment.s))

    def _summary(self, error: torch.Tensor, scale: torch.Tensor) -> dict:
        out = {"ate": rmse(error), "n_positions": len(error)}
        if self.align in (AlignMode.SIM3, AlignMode.SCALE):
            out["scale"] = float(scale.mean()) if len(scale) else math.nan
        return out

    def compute(self) -> dict:
        data = self._gathered()
        per_sequence = {}
        for i, name in enumerate(data.names):
            rows, values = data.of(i)
            per_sequence[name] = self._summary(rows["error"], values["scale"])
        pooled = self._summary(data.rows["error"], data.values["scale"])
        return {**pooled, "per_sequence": per_sequence, "average": average(per_sequence, ("ate",))}
