"""TUM RGB-D relative pose error over a fixed time delta (`evaluate_rpe.py --fixed_delta`), as
docs/metrics.md defines it. The ATE is in `dvo.metrics.ate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from dvo.geometry import rotation_angle
from dvo.metrics.ate import rmse
from dvo.metrics.sequences import SequenceMetric, average

RPE_DELTA = 1.0  # s, the seed paper's TUM tables (translational RPE in m/s)
GT_GAP_FACTOR = 2.0  # a pair is dropped when an end is farther than this x median gt interval from gt


def nearest_index(sorted_stamps: torch.Tensor, query: torch.Tensor) -> torch.Tensor:
    """Index of the stamp closest to each query (`find_closest_index` of the TUM tools).

    Args:
        sorted_stamps: (N,) increasing, N >= 1.
        query: (M,).

    Returns:
        (M,) long; on an exact tie the earlier stamp.
    """
    right = torch.searchsorted(sorted_stamps, query).clamp(max=len(sorted_stamps) - 1)
    left = (right - 1).clamp(min=0)
    closer_left = (query - sorted_stamps[left]).abs() <= (sorted_stamps[right] - query).abs()
    return torch.where(closer_left, left, right)


@dataclass
class RpeErrors:
    """Relative pose errors of P pose pairs.

    Attributes:
        trans: (P,) `||E[:3, 3]||`, metres (m/s for a delta of 1 s).
        rot: (P,) rotation angle of E, radians.
        pairs: (P, 2) long, estimate indices (i, j) of each pair.
    """

    trans: torch.Tensor
    rot: torch.Tensor
    pairs: torch.Tensor


def rpe_errors(
    est_stamps: torch.Tensor,
    est_poses: torch.Tensor,
    gt_stamps: torch.Tensor,
    gt_poses: torch.Tensor,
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
    est_stamps, gt_stamps = est_stamps.double(), gt_stamps.double()
    i = torch.arange(len(est_stamps), device=est_stamps.device)
    j = nearest_index(est_stamps, est_stamps + delta)
    i, j = i[j != len(est_stamps) - 1], j[j != len(est_stamps) - 1]
    max_gap = GT_GAP_FACTOR * torch.quantile(gt_stamps[1:] - gt_stamps[:-1], 0.5)  # numpy.median
    gi, gj = nearest_index(gt_stamps, est_stamps[i]), nearest_index(gt_stamps, est_stamps[j])
    near = ((gt_stamps[gi] - est_stamps[i]).abs() <= max_gap) & ((gt_stamps[gj] - est_stamps[j]).abs() <= max_gap)
    i, j, gi, gj = i[near], j[near], gi[near], gj[near]
    P, Q = est_poses.double(), gt_poses.double()
    # The tool's `ominus(scale(ominus(P_j, P_i), s), ominus(Q_j, Q_i))`, ominus(a, b) = inv(a) @ b:
    # E = inv(inv(P_j) P_i with scaled translation) @ inv(Q_j) Q_i = P_rel @ inv(Q_rel).
    back = torch.linalg.inv(P[j]) @ P[i]
    back[:, :3, 3] *= scale
    E = torch.linalg.inv(back) @ (torch.linalg.inv(Q[gj]) @ Q[gi])
    return RpeErrors(trans=E[:, :3, 3].norm(dim=-1), rot=rotation_angle(E), pairs=torch.stack([i, j], -1))


class RelativePoseError(SequenceMetric):
    """TUM RPE over a fixed time delta: translational RMSE (m per delta) and rotational RMSE (deg).

    `update(est_stamps, est_poses, gt_stamps, gt_poses, sequence, scale)` takes whole trajectories
    of one sequence (see `rpe_errors`; no random subsampling of pairs). `compute()` returns the
    pooled `rpe_trans`, `rpe_rot` and `n_pairs` over all pairs, `per_sequence`, and the `average`
    of the per-sequence values.

    Args:
        delta: seconds between the poses of a pair (1 s gives `rpe_trans` in m/s).
    """

    ROWS = ("trans", "rot")

    def __init__(self, delta: float = RPE_DELTA, **kwargs) -> None:
        super().__init__(**kwargs)
        self.delta = delta

    def update(
        self,
        est_stamps: torch.Tensor,
        est_poses: torch.Tensor,
        gt_stamps: torch.Tensor,
        gt_poses: torch.Tensor,
        sequence: str = "",
        scale: float = 1.0,
    ) -> None:
        e = rpe_errors(est_stamps, est_poses, gt_stamps, gt_poses, self.delta, scale)
        self._append(sequence, {"trans": e.trans, "rot": e.rot})

    @staticmethod
    def _summary(rows: dict[str, torch.Tensor]) -> dict:
        return {
            "rpe_trans": rmse(rows["trans"]),
            "rpe_rot": math.degrees(rmse(rows["rot"])),
            "n_pairs": len(rows["trans"]),
        }

    def compute(self) -> dict:
        data = self._gathered()
        per_sequence = {name: self._summary(data.of(i)[0]) for i, name in enumerate(data.names)}
        averaged = average(per_sequence, ("rpe_trans", "rpe_rot"))
        return {**self._summary(data.rows), "per_sequence": per_sequence, "average": averaged}
