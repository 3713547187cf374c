"""Umeyama alignment of estimated positions onto ground truth (Umeyama 1991), and when it is undefined."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

MIN_POSITIONS = 3  # se3 and sim3 fit a rotation: fewer positions leave it undetermined (or the error 0)
STILL_TOLERANCE = 1e-12  # positions whose spread is below this share of their magnitude do not move


class AlignMode(str, Enum):
    """How an estimated trajectory is aligned to the ground truth (docs/metrics.md)."""

    NONE = "none"
    SE3 = "se3"  # rotation and translation (Umeyama without scale)
    SIM3 = "sim3"  # rotation, translation and scale (7-DoF Umeyama)
    SCALE = "scale"  # scale only, about the origin (least squares)


@dataclass
class Alignment:
    """A similarity `x -> s R x + t` mapping estimate positions onto ground-truth positions.

    Attributes:
        R: (3, 3).
        t: (3,).
        s: scale (1 unless the mode estimates it; nan where it is undefined).
    """

    R: np.ndarray
    t: np.ndarray
    s: float

    def apply_points(self, x: np.ndarray) -> np.ndarray:
        """Map points (N, 3) -> (N, 3)."""
        return self.s * (np.asarray(x, dtype=np.float64) @ self.R.T) + self.t


def _pair(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    src, dst = np.asarray(src, dtype=np.float64), np.asarray(dst, dtype=np.float64)
    if src.ndim != 2 or src.shape[1] != 3 or src.shape != dst.shape:
        raise ValueError(f"src and dst must both be (N, 3), got {src.shape} and {dst.shape}")
    return src, dst


def umeyama(src: np.ndarray, dst: np.ndarray, mode: AlignMode | str = AlignMode.SE3) -> Alignment:
    """Least-squares alignment `dst ~ s R src + t` (Umeyama 1991, eqs. 34-42).

    Args:
        src: (N, 3) estimated positions.
        dst: (N, 3) ground-truth positions.
        mode: `none` (identity), `se3`, `sim3`, or `scale` (s only: `s = <src, dst> / <src, src>`).

    Returns:
        The `Alignment`; its scale is nan where it is 0/0 (see `degeneracy`).

    Raises:
        ValueError: se3 or sim3 with fewer than `MIN_POSITIONS` positions.
    """
    src, dst = _pair(src, dst)
    mode = AlignMode(mode)
    if mode is AlignMode.NONE:
        return Alignment(np.eye(3), np.zeros(3), 1.0)
    if mode is AlignMode.SCALE:
        norm = float(np.sum(src * src))
        return Alignment(np.eye(3), np.zeros(3), float(np.sum(src * dst)) / norm if norm > 0 else math.nan)
    if len(src) < MIN_POSITIONS:
        raise ValueError(f"{mode.value} alignment needs at least {MIN_POSITIONS} positions, got {len(src)}")
    mu_src, mu_dst = src.mean(0), dst.mean(0)
    x, y = src - mu_src, dst - mu_dst
    U, D, Vh = np.linalg.svd(y.T @ x / len(src))  # of the cross-covariance, eq. 38
    S = np.array([1.0, 1.0, -1.0 if np.linalg.det(U) * np.linalg.det(Vh) < 0 else 1.0])
    R = U @ np.diag(S) @ Vh  # eq. 40
    s = 1.0
    if mode is AlignMode.SIM3:
        var_src = float(np.sum(x * x)) / len(src)  # eq. 36
        s = float(D @ S) / var_src if var_src > 0 else math.nan  # eq. 42
    return Alignment(R, mu_dst - s * (R @ mu_src), s)  # eq. 41


def is_still(positions: np.ndarray) -> bool:
    """Whether (N, 3) positions do not move: their spread is within `STILL_TOLERANCE` of their magnitude."""
    p = np.asarray(positions, dtype=np.float64)
    return float(np.ptp(p, axis=0).max()) <= STILL_TOLERANCE * max(1.0, float(np.abs(p).max()))


def degeneracy(src: np.ndarray, dst: np.ndarray, mode: AlignMode | str) -> str | None:
    """Why `umeyama(src, dst, mode)` is undefined, or None where it is defined.

    `se3` and `sim3` need `MIN_POSITIONS` positions; `sim3` also needs an estimate that moves (its scale is
    0/0 otherwise, where evo refuses too) and a ground truth that moves (scale 0 would shrink the estimate to
    a point); `scale` needs an estimate that leaves the origin. Positions on a line are fine: the rotation
    about the line is then free, but every position error is the same for each optimal rotation.

    Args:
        src: (N, 3) estimated positions.
        dst: (N, 3) ground-truth positions.
        mode: the alignment.
    """
    src, dst = _pair(src, dst)
    mode = AlignMode(mode)
    if mode in (AlignMode.SE3, AlignMode.SIM3) and len(src) < MIN_POSITIONS:
        return f"{mode.value} alignment needs at least {MIN_POSITIONS} positions, got {len(src)}"
    if mode is AlignMode.SIM3 and is_still(src):
        return f"the estimate does not move (all its {len(src)} positions are equal): sim3 cannot fit a scale"
    if mode is AlignMode.SIM3 and is_still(dst):
        return "the ground truth does not move: sim3 would shrink the estimate to a point"
    if mode is AlignMode.SCALE and not np.any(src):
        return "the estimate stays at the origin: there is no scale to fit"
    return None
