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
import torch

from dvo.geometry import rotation_angle
from dvo.metrics.sequences import SequenceMetric, average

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

    t_err: torch.Tensor
    r_err: torch.Tensor
    length: torch.Tensor
    speed: torch.Tensor


def path_distances(positions: torch.Tensor) -> torch.Tensor:
    """Cumulative path length, `dist[0] = 0`, `dist[i] = dist[i-1] + ||p[i] - p[i-1]||` (step 1).

    Summed sequentially in float32, as the devkit's `trajectoryDistances`: the search for `last`
    compares with these sums, and float64 sums pick another last frame for a few segments of every
    KITTI sequence (4 of 3,283 on 00), which can also change the number of segments.

    Args:
        positions: (N, 3).

    Returns:
        (N,) float32 metres.
    """
    p = positions.detach().double().cpu().numpy()
    d = (p[:-1] - p[1:]).astype(np.float32)
    steps = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    dist = np.concatenate([np.zeros(1, np.float32), np.add.accumulate(steps, dtype=np.float32)])
    return torch.from_numpy(dist).to(positions.device)


def segment_errors(
    est: torch.Tensor, gt: torch.Tensor, lengths: tuple[float, ...] = LENGTHS, step: int = STEP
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
    if est.shape != gt.shape or est.dim() != 3 or est.shape[-2:] != (4, 4):
        raise ValueError(f"est and gt must both be (N, 4, 4), got {tuple(est.shape)} and {tuple(gt.shape)}")
    est, gt = est.double(), gt.double()
    dist = path_distances(gt[:, :3, 3])
    L32 = torch.tensor(lengths, dtype=torch.float32, device=gt.device)
    first = torch.arange(0, len(gt), step, device=gt.device)[:, None].expand(-1, len(L32))
    last = torch.searchsorted(dist, dist[first] + L32, right=True)  # first index with dist > dist[first] + L
    found = last < len(gt)
    first, last, L = first[found], last[found], L32.double().expand_as(found)[found]
    # The devkit inverts with a general matrix inverse: on stored (not exactly orthonormal) rotations
    # the rigid inverse [R^T, -R^T t] gives visibly different r_err, so use linalg.inv as it does.
    delta_gt = torch.linalg.inv(gt[first]) @ gt[last]
    delta_est = torch.linalg.inv(est[first]) @ est[last]
    E = torch.linalg.inv(delta_est) @ delta_gt  # step 5
    return Segments(
        t_err=E[:, :3, 3].norm(dim=-1) / L,
        # The devkit sums the diagonal of E in float32; near zero angle arccos magnifies that rounding
        # (about 1e-4 of r_rel on KITTI 00), so the trace is taken in float32 as there.
        r_err=rotation_angle(E.float()).double() / L,
        length=L,
        speed=L / (FRAME_PERIOD * (last - first + 1)),
    )


def drift(t_err: torch.Tensor, r_err: torch.Tensor) -> dict[str, float]:
    """Flat means over segments (step 8): `t_rel` %, `r_rel` deg/100 m, `n_segments`.

    Args:
        t_err: (S,) m/m.
        r_err: (S,) rad/m.
    """
    n = len(t_err)
    if n == 0:
        return {"t_rel": math.nan, "r_rel": math.nan, "n_segments": 0}
    return {"t_rel": T_SCALE * float(t_err.mean()), "r_rel": R_SCALE * float(r_err.mean()), "n_segments": n}


def _binned(
    key: torch.Tensor,
    centres: tuple[float, ...],
    half_width: float,
    t_err: torch.Tensor,
    r_err: torch.Tensor,
    name: str,
) -> list[dict]:
    """Mean drift per bin `|key - centre| < half_width`, for bins with at least MIN_SEGMENTS segments."""
    c = torch.tensor(centres, dtype=torch.float64, device=key.device)
    member = ((key[:, None] - c[None, :]).abs() < half_width).double()  # (S, bins)
    n = member.sum(0)
    t = (member * t_err[:, None]).sum(0) / n.clamp_min(1)
    r = (member * r_err[:, None]).sum(0) / n.clamp_min(1)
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


class KittiDrift(SequenceMetric):
    """KITTI drift over whole sequences, pooled and per sequence.

    `update(est, gt, sequence)` takes the complete trajectory of one sequence ((N, 4, 4) each;
    frame i on row i). `compute()` returns the pooled values over all segments of all sequences
    (`t_rel`, `r_rel`, `n_segments`, `per_length`, `per_speed`), `per_sequence` (the same per
    sequence name) and `average` (the plain mean of the per-sequence `t_rel` and `r_rel`).
    """

    ROWS = ("t_err", "r_err", "length", "speed")

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "", scale: float = 1.0) -> None:
        """Add one sequence; `scale` multiplies the estimated translations first (monocular methods)."""
        if scale != 1.0:
            est = est.double().clone()
            est[:, :3, 3] *= scale
        s = segment_errors(est, gt)
        self._append(sequence, {"t_err": s.t_err, "r_err": s.r_err, "length": s.length, "speed": s.speed})

    def compute(self) -> dict:
        data = self._gathered()
        per_sequence = {name: summarise(Segments(**data.of(i)[0])) for i, name in enumerate(data.names)}
        pooled = summarise(Segments(**data.rows))
        return {**pooled, "per_sequence": per_sequence, "average": average(per_sequence, AVERAGED)}
