"""KITTI odometry drift, `t_rel` (%) and `r_rel` (deg/100 m), as the devkit's `evaluate_odometry.cpp`.

The steps of docs/metrics.md (the devkit's algorithm), vectorised over all segments:

1. `dist[i] = dist[i-1] + ||t_gt[i] - t_gt[i-1]||`, path length along the ground truth;
2. start frames `first = 0, 10, 20, ...`; lengths `L = 100, 200, ..., 800` m;
4. `last` = first frame with `dist[last] > dist[first] + L` (`searchsorted`, right side); none: skip;
5. `E = inv(inv(est[first]) @ est[last]) @ (inv(gt[first]) @ gt[last])`;
6. `r_err = arccos(clip((tr E_3x3 - 1) / 2, -1, 1)) / L`, `t_err = ||E[:3, 3]|| / L`;
7. `speed = L / (0.1 s * (last - first + 1))`, a binning key only;
8. headline numbers: flat means over segments, `t_rel = 100 mean(t_err)`, `r_rel = mean(r_err) 180/pi 100`.

Segments of several sequences are pooled before the mean, as the KITTI server does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dvo.core.poses import inverse, rotation_angle
from dvo.core.stats import average

LENGTHS = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)  # m
STEP = 10  # frames between start frames (1 s at KITTI's 10 Hz)
FRAME_PERIOD = 0.1  # s
SPEEDS = tuple(float(s) for s in range(2, 25, 2))  # m/s, centres of the per-speed bins
SPEED_HALF_WIDTH = 2.0  # m/s, a segment counts in bin s where |speed - s| < this (bins overlap)
LENGTH_HALF_WIDTH = 1.0  # m, as the devkit's `fabs(len - lengths[i]) < 1.0`
MIN_SEGMENTS = 3  # a length or speed bin is reported with at least this many segments
T_SCALE = 100.0  # m/m -> %
R_SCALE = 180.0 / math.pi * 100.0  # rad/m -> deg/100 m
AVERAGED = ("t_rel", "r_rel")  # the values of the plain average over sequences


@dataclass
class Segments:
    """Per-segment errors (S segments).

    Attributes:
        t_err: (S,) translational error per metre, m/m.
        r_err: (S,) rotational error per metre, rad/m.
        length: (S,) segment length L, m.
        speed: (S,) m/s.
    """

    t_err: np.ndarray
    r_err: np.ndarray
    length: np.ndarray
    speed: np.ndarray

    @classmethod
    def concatenate(cls, parts: list[Segments]) -> Segments:
        """The segments of all `parts` in order (none: no segments)."""
        fields = ("t_err", "r_err", "length", "speed")
        return cls(*(np.concatenate([np.zeros(0), *(getattr(p, f) for p in parts)]) for f in fields))


def path_distances(positions: np.ndarray) -> np.ndarray:
    """Cumulative path length, `dist[0] = 0`, `dist[i] = dist[i-1] + ||p[i] - p[i-1]||` (step 1).

    Summed sequentially in float32, as the devkit's `trajectoryDistances`: the search for `last`
    compares with these sums, and float64 sums pick another last frame for a few segments of every
    KITTI sequence (4 of 3,283 on 00), which can also change the number of segments.

    Args:
        positions: (N, 3).

    Returns:
        (N,) float32 metres.
    """
    p = np.asarray(positions, dtype=np.float64)
    d = (p[:-1] - p[1:]).astype(np.float32)
    steps = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    return np.concatenate([np.zeros(1, np.float32), np.add.accumulate(steps, dtype=np.float32)])


def segment_errors(
    est: np.ndarray, gt: np.ndarray, lengths: tuple[float, ...] = LENGTHS, step: int = STEP
) -> Segments:
    """Drift of every devkit segment of one sequence (steps 1-7).

    Args:
        est: (N, 4, 4) estimated poses `T_w_c`, frame i on row i.
        gt: (N, 4, 4) ground-truth poses.
        lengths: segment lengths, m.
        step: frames between start frames.

    Returns:
        The `Segments`, ordered by start frame, then length (as the devkit).
    """
    est, gt = np.asarray(est, dtype=np.float64), np.asarray(gt, dtype=np.float64)
    if est.shape != gt.shape or est.ndim != 3 or est.shape[-2:] != (4, 4):
        raise ValueError(f"est and gt must both be (N, 4, 4), got {est.shape} and {gt.shape}")
    dist = path_distances(gt[:, :3, 3])
    L32 = np.asarray(lengths, dtype=np.float32)
    first = np.repeat(np.arange(0, len(gt), step)[:, None], len(L32), axis=1)
    last = np.searchsorted(dist, dist[first] + L32, side="right")  # first index with dist > dist[first] + L
    found = last < len(gt)
    first, last, L = first[found], last[found], np.broadcast_to(L32.astype(np.float64), found.shape)[found]
    # The devkit inverts with a general matrix inverse: on stored (not exactly orthonormal) rotations
    # the rigid inverse [R^T, -R^T t] gives visibly different r_err, so invert exactly as it does.
    delta_gt = inverse(gt[first]) @ gt[last]
    delta_est = inverse(est[first]) @ est[last]
    E = inverse(delta_est) @ delta_gt  # step 5
    return Segments(
        t_err=np.linalg.norm(E[:, :3, 3], axis=-1) / L,
        # The devkit sums the diagonal of E in float32; near zero angle arccos magnifies that rounding
        # (about 1e-4 of r_rel on KITTI 00), so the trace is taken in float32 as there.
        r_err=rotation_angle(E.astype(np.float32)).astype(np.float64) / L,
        length=L,
        speed=L / (FRAME_PERIOD * (last - first + 1)),
    )


def drift(t_err: np.ndarray, r_err: np.ndarray) -> dict[str, float]:
    """Flat means over segments (step 8): `t_rel` %, `r_rel` deg/100 m, `n_segments`.

    Args:
        t_err: (S,) m/m.
        r_err: (S,) rad/m.
    """
    n = len(t_err)
    if n == 0:
        return {"t_rel": math.nan, "r_rel": math.nan, "n_segments": 0}
    return {"t_rel": T_SCALE * float(np.mean(t_err)), "r_rel": R_SCALE * float(np.mean(r_err)), "n_segments": n}


def _binned(
    key: np.ndarray, centres: tuple[float, ...], half_width: float, t_err: np.ndarray, r_err: np.ndarray, name: str
) -> list[dict]:
    """Mean drift per bin `|key - centre| < half_width`, for bins with at least MIN_SEGMENTS segments."""
    member = np.abs(key[:, None] - np.asarray(centres)[None, :]) < half_width  # (S, bins)
    n = member.sum(0)
    t = (member * t_err[:, None]).sum(0) / np.maximum(n, 1)
    r = (member * r_err[:, None]).sum(0) / np.maximum(n, 1)
    return [
        {name: centres[i], "t_rel": T_SCALE * float(t[i]), "r_rel": R_SCALE * float(r[i]), "n_segments": int(n[i])}
        for i in range(len(centres))
        if n[i] >= MIN_SEGMENTS
    ]


def drift_tables(segments: Segments) -> dict[str, list[dict]]:
    """Per-length and per-speed mean drift (METRICS.md item 11), `t_rel` % and `r_rel` deg/100 m.

    Returns:
        `{"per_length": [{"length", "t_rel", "r_rel", "n_segments"}, ...], "per_speed": [{"speed", ...}]}`.
    """
    s = segments
    return {
        "per_length": _binned(s.length, LENGTHS, LENGTH_HALF_WIDTH, s.t_err, s.r_err, "length"),
        "per_speed": _binned(s.speed, SPEEDS, SPEED_HALF_WIDTH, s.t_err, s.r_err, "speed"),
    }


def summarise(segments: Segments) -> dict:
    """`drift` and `drift_tables` of a set of segments in one dict."""
    return {**drift(segments.t_err, segments.r_err), **drift_tables(segments)}


def drift_report(per_sequence: dict[str, Segments]) -> dict:
    """Drift of several sequences: pooled over all their segments (the KITTI server), per sequence, and the
    plain average of the per-sequence `t_rel` and `r_rel` (the papers' "Avg" row).

    Returns:
        `{t_rel, r_rel, n_segments, per_length, per_speed, "per_sequence": {name: summarise(...)},
        "average": {t_rel, r_rel}}`.
    """
    summaries = {name: summarise(s) for name, s in per_sequence.items()}
    pooled = summarise(Segments.concatenate(list(per_sequence.values())))
    return {**pooled, "per_sequence": summaries, "average": average(summaries, AVERAGED)}


def short_path_reason(gt_positions: np.ndarray) -> str | None:
    """Why a sequence has no drift segment (its ground-truth path is not longer than the shortest length),
    or None when it has one.

    Args:
        gt_positions: (N, 3).
    """
    length = float(path_distances(gt_positions)[-1])
    if length > LENGTHS[0]:
        return None
    return f"t_rel/r_rel need a ground-truth path longer than {LENGTHS[0]:g} m; this one is {length:.1f} m"
