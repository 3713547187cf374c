"""Absolute trajectory error (ATE): RMSE of positions after alignment, as `evaluate_ate.py`.

`e_i = ||s R p_i + t - q_i||` with `(s, R, t)` from Umeyama's method on the associated positions
(`se3` as the TUM tool, `sim3` with the scale for monocular estimates, `scale` only, or `none`).
"""

from __future__ import annotations

import math

import numpy as np

from dvo.core.align import Alignment, AlignMode, umeyama
from dvo.core.stats import average, rmse


def positions(x: np.ndarray) -> np.ndarray:
    """(N, 3) positions of (N, 3) positions or (N, 4, 4) poses."""
    x = np.asarray(x, dtype=np.float64)
    return x[:, :3, 3] if x.shape[-2:] == (4, 4) else x


def ate_errors(
    est: np.ndarray, gt: np.ndarray, align: AlignMode | str = AlignMode.SE3
) -> tuple[np.ndarray, Alignment]:
    """Position errors after aligning the estimate onto the ground truth.

    Args:
        est: (N, 3) estimated positions or (N, 4, 4) poses, associated with
        gt: (N, 3) ground-truth positions or (N, 4, 4) poses.
        align: `none`, `se3`, `sim3` or `scale`.

    Returns:
        (N,) errors in metres, and the `Alignment` (estimate -> ground truth).
    """
    p, q = positions(est), positions(gt)
    alignment = umeyama(p, q, align)
    return np.linalg.norm(alignment.apply_points(p) - q, axis=-1), alignment


def ate_summary(errors: np.ndarray, scales: np.ndarray | None = None) -> dict:
    """`ate` (RMSE, m) and `n_positions` of (N,) errors, and the mean of the fitted (U,) `scales` when given."""
    out = {"ate": rmse(errors), "n_positions": len(errors)}
    if scales is not None:
        out["scale"] = float(np.mean(scales)) if len(scales) else math.nan
    return out


def ate_report(errors: dict[str, np.ndarray], scales: dict[str, np.ndarray] | None = None) -> dict:
    """ATE of several sequences: pooled (RMSE over all positions), per sequence, and the plain average.

    Args:
        errors: sequence -> (N,) position errors.
        scales: sequence -> (U,) scales fitted to it (one per alignment), for `sim3` and `scale`.

    Returns:
        `{ate, n_positions[, scale], "per_sequence": {name: {ate, n_positions[, scale]}}, "average": {ate}}`.
    """
    per_sequence = {name: ate_summary(e, None if scales is None else scales[name]) for name, e in errors.items()}
    pooled_scales = None if scales is None else np.concatenate([np.zeros(0), *scales.values()])
    pooled = ate_summary(np.concatenate([np.zeros(0), *errors.values()]), pooled_scales)
    return {**pooled, "per_sequence": per_sequence, "average": average(per_sequence, ("ate",))}
