"""TUM RGB-D relative pose error over a fixed time delta (`evaluate_rpe.py --fixed_delta`), as
docs/metrics.md defines it. The ATE is in `dvo.core.ate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dvo.core.poses import inverse, rotation_angle
from dvo.core.stats import average, rmse

RPE_DELTA = 1.0  # s, the seed paper's TUM tables (translational RPE in m/s)
GT_GAP_FACTOR = 2.0  # a pair is dropped when an end is farther than this x median gt interval from gt


def nearest_index(sorted_stamps: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Index of the stamp closest to each query (`find_closest_index` of the TUM tools).

    Args:
        sorted_stamps: (N,) increasing, N >= 1.
        query: (M,).

    Returns:
        (M,) int; on an exact tie the earlier stamp.
    """
    right = np.minimum(np.searchsorted(sorted_stamps, query), len(sorted_stamps) - 1)
    left = np.maximum(right - 1, 0)
    closer_left = np.abs(query - sorted_stamps[left]) <= np.abs(sorted_stamps[right] - query)
    return np.where(closer_left, left, right)


@dataclass
class RpeErrors:
    """Relative pose errors of P pose pairs.

    Attributes:
        trans: (P,) `||E[:3, 3]||`, metres (m/s for a delta of 1 s).
        rot: (P,) rotation angle of E, radians.
        pairs: (P, 2) int, estimate indices (i, j) of each pair.
        gt_pairs: (P, 2) int, ground-truth indices matched to i and j.
    """

    trans: np.ndarray
    rot: np.ndarray
    pairs: np.ndarray
    gt_pairs: np.ndarray


def rpe_errors(
    est_stamps: np.ndarray,
    est_poses: np.ndarray,
    gt_stamps: np.ndarray,
    gt_poses: np.ndarray,
    delta: float = RPE_DELTA,
    scale: float = 1.0,
) -> RpeErrors:
    """Relative pose errors over a fixed time delta, as `evaluate_rpe.py --fixed_delta --delta_unit s`.

    For every estimate pose i, j is the estimate pose with the stamp closest to `t_i + delta`; the
    pair is dropped when j is the last estimate pose. Both ends are matched to the nearest ground
    truth stamp, and the pair is dropped when either match is farther than `GT_GAP_FACTOR` times the
    median ground-truth interval. With `P_rel = inv(P_i) @ P_j` (translation scaled by `scale`) and
    `Q_rel = inv(Q_i) @ Q_j`, the error is `E = P_rel @ inv(Q_rel)`.

    Unlike the TUM tool, which draws a random sample of 10,000 pairs when there are more, every
    pair is kept, so the result is deterministic (and equal to the tool's below 10,000 pairs).

    Args:
        est_stamps: (N,) increasing seconds of
        est_poses: (N, 4, 4) estimated `T_w_c`.
        gt_stamps: (M,) increasing seconds (M >= 2) of
        gt_poses: (M, 4, 4) ground truth.
        delta: seconds between the two poses of a pair.
        scale: factor on the estimate's translations (monocular estimates).

    Returns:
        The `RpeErrors`.
    """
    est_stamps, gt_stamps = np.asarray(est_stamps, np.float64), np.asarray(gt_stamps, np.float64)
    P, Q = np.asarray(est_poses, np.float64), np.asarray(gt_poses, np.float64)
    j = nearest_index(est_stamps, est_stamps + delta)
    i = np.flatnonzero(j != len(est_stamps) - 1)
    j = j[i]
    max_gap = GT_GAP_FACTOR * np.median(np.diff(gt_stamps))
    gi, gj = nearest_index(gt_stamps, est_stamps[i]), nearest_index(gt_stamps, est_stamps[j])
    near = (np.abs(gt_stamps[gi] - est_stamps[i]) <= max_gap) & (np.abs(gt_stamps[gj] - est_stamps[j]) <= max_gap)
    i, j, gi, gj = i[near], j[near], gi[near], gj[near]
    # The tool's `ominus(scale(ominus(P_j, P_i), s), ominus(Q_j, Q_i))`, ominus(a, b) = inv(a) @ b:
    # E = inv(inv(P_j) P_i with scaled translation) @ inv(Q_j) Q_i = P_rel @ inv(Q_rel).
    back = inverse(P[j]) @ P[i]
    back[:, :3, 3] *= scale
    E = inverse(back) @ (inverse(Q[gj]) @ Q[gi])
    return RpeErrors(
        trans=np.linalg.norm(E[:, :3, 3], axis=-1),
        rot=rotation_angle(E),
        pairs=np.stack([i, j], -1),
        gt_pairs=np.stack([gi, gj], -1),
    )


def rpe_summary(trans: np.ndarray, rot: np.ndarray) -> dict:
    """`rpe_trans` (RMSE, m per delta), `rpe_rot` (RMSE, deg) and `n_pairs` of (P,) pair errors (m, rad)."""
    return {"rpe_trans": rmse(trans), "rpe_rot": math.degrees(rmse(rot)), "n_pairs": len(trans)}


def rpe_report(per_sequence: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict:
    """RPE of several sequences, sequence -> (trans, rot) pair errors: pooled over all pairs, per sequence,
    and the plain average `{rpe_trans, rpe_rot}` of the per-sequence values."""
    summaries = {name: rpe_summary(*errors) for name, errors in per_sequence.items()}
    trans, rot = ([np.zeros(0), *(e[k] for e in per_sequence.values())] for k in (0, 1))
    pooled = rpe_summary(np.concatenate(trans), np.concatenate(rot))
    return {**pooled, "per_sequence": summaries, "average": average(summaries, ("rpe_trans", "rpe_rot"))}
