"""TUM relative pose error as a DDP-safe torchmetrics `Metric`; the formulas are `dvo.core.tum`."""

from __future__ import annotations

import torch

from dvo.core.tum import RPE_DELTA, rpe_errors, rpe_report
from dvo.metrics.sequences import SequenceMetric, to_numpy


class RelativePoseError(SequenceMetric):
    """TUM RPE over a fixed time delta: translational RMSE (m per delta) and rotational RMSE (deg).

    `update(est_stamps, est_poses, gt_stamps, gt_poses, sequence, scale)` takes whole trajectories
    of one sequence (see `dvo.core.tum.rpe_errors`; no random subsampling of pairs). `compute()` returns
    the pooled `rpe_trans`, `rpe_rot` and `n_pairs` over all pairs, `per_sequence`, and the `average`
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
        est_t, est_T, gt_t, gt_T = (to_numpy(x) for x in (est_stamps, est_poses, gt_stamps, gt_poses))
        e = rpe_errors(est_t, est_T, gt_t, gt_T, self.delta, scale)
        self._append(sequence, {"trans": e.trans, "rot": e.rot})

    def compute(self) -> dict:
        return rpe_report({name: (rows["trans"], rows["rot"]) for name, (rows, _) in self._by_sequence().items()})
