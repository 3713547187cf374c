"""The learning diagnostics `speed_corr` and `yaw_corr` (`dvo.core.motion`) for tensors, and as a DDP-safe
torchmetrics `Metric`."""

from __future__ import annotations

import torch

from dvo.core import motion
from dvo.core.motion import frame_motion, is_constant, motion_report
from dvo.metrics.sequences import SequenceMetric, to_numpy

__all__ = ["MotionCorrelation", "frame_motion", "is_constant", "motion_diagnostics"]


def motion_diagnostics(est: torch.Tensor, gt: torch.Tensor) -> dict[str, float]:
    """`dvo.core.motion.motion_diagnostics` of (N, 4, 4) pose tensors on any device."""
    return motion.motion_diagnostics(to_numpy(est), to_numpy(gt))


class MotionCorrelation(SequenceMetric):
    """`speed_corr` and `yaw_corr` per sequence and their means over sequences (nans skipped), DDP-safe.

    `update(est, gt, sequence)` takes the (N, 4, 4) poses of one sequence; its per-frame speeds and yaw
    rates are the metric's rows, so a DDP gather brings every rank's sequences to every rank.
    `compute()` returns `per_sequence` (`speed_corr`, `yaw_corr`, `speed_std_ratio`) and the means
    `speed_corr`, `yaw_corr` (`dvo.core.motion.motion_report`).
    """

    ROWS = ("speed_est", "speed_gt", "yaw_est", "yaw_gt")

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "") -> None:
        if est.shape != gt.shape:
            raise ValueError(f"estimate {tuple(est.shape)} and ground truth {tuple(gt.shape)} differ in shape")
        (speed_est, yaw_est), (speed_gt, yaw_gt) = frame_motion(to_numpy(est)), frame_motion(to_numpy(gt))
        self._append(sequence, {"speed_est": speed_est, "speed_gt": speed_gt, "yaw_est": yaw_est, "yaw_gt": yaw_gt})

    def compute(self) -> dict:
        return motion_report({name: (rows["speed_est"], rows["speed_gt"], rows["yaw_est"], rows["yaw_gt"])
                              for name, (rows, _) in self._by_sequence().items()})
