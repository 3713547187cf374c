"""Learning diagnostics: does an estimated trajectory follow the true motion frame by frame?

A falling loss or a moderate drift can come from a network that predicts one typical motion for every
frame. These diagnostics compare the per-frame motion of an estimate with the truth:

* `speed_corr`: Pearson correlation of the translation length ||t|| of each frame step;
* `yaw_corr`: Pearson correlation of the yaw rate, the rotation about the camera's vertical axis (y,
  pointing down in the KITTI and TUM camera frames): component y of `so3_log` of each step's rotation;
* `speed_std_ratio`: std of the estimated speeds over std of the true ones; near 0 the estimate is (nearly)
  constant whatever the images (`is_constant`).

A correlation is NaN ("not measurable") when the estimate is exactly constant or the truth varies less than
`MIN_SPEED_STD` / `MIN_YAW_STD` (a straight sequence has no yaw rate to follow: its tiny numerical wobble
would give a meaningless correlation); means over sequences skip NaNs.
"""

from __future__ import annotations

import math

import torch

from dvo.geometry import relative_poses, so3_log
from dvo.metrics.sequences import SequenceMetric

YAW_AXIS = 1  # camera y: the vertical axis of KITTI's and TUM's camera frames
MIN_SPEED_STD = 1e-3  # m per frame: the truth's speed must vary at least this much for speed_corr
MIN_YAW_STD = 1e-3  # rad per frame (0.06 deg): the truth must turn at least this much for yaw_corr
CONSTANT_RATIO = 0.05  # an estimate whose speed varies less than this share of the truth's is "constant"


def frame_motion(T_w_c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Speed and yaw rate of each frame step of a trajectory.

    Args:
        T_w_c: (N, 4, 4) poses.

    Returns:
        (N-1,) translation lengths (m per frame) and (N-1,) yaw angles (rad per frame), float64.
    """
    rel = relative_poses(T_w_c.double())
    return rel[:, :3, 3].norm(dim=-1), so3_log(rel[:, :3, :3])[:, YAW_AXIS]


def pearson(a: torch.Tensor, b: torch.Tensor, min_std: float = 0.0) -> float:
    """Pearson correlation of two (n,) series; NaN if n < 2, either is constant, or the std of `b` (the
    truth) is below `min_std`."""
    if len(a) < 2 or float(b.double().std()) < min_std:
        return float("nan")
    a, b = a.double() - a.double().mean(), b.double() - b.double().mean()
    denominator = a.norm() * b.norm()
    return float(a @ b / denominator) if denominator > 0 else float("nan")


def motion_diagnostics(est: torch.Tensor, gt: torch.Tensor) -> dict[str, float]:
    """`speed_corr`, `yaw_corr` and `speed_std_ratio` of an estimate against the truth.

    Args:
        est, gt: (N, 4, 4) poses of the same frames.
    """
    if est.shape != gt.shape:
        raise ValueError(f"estimate {tuple(est.shape)} and ground truth {tuple(gt.shape)} differ in shape")
    (speed_est, yaw_est), (speed_gt, yaw_gt) = frame_motion(est), frame_motion(gt)
    return _diagnostics(speed_est, speed_gt, yaw_est, yaw_gt)


def _diagnostics(speed_est: torch.Tensor, speed_gt: torch.Tensor, yaw_est: torch.Tensor,
                 yaw_gt: torch.Tensor) -> dict[str, float]:
    """`motion_diagnostics` from the (n,) per-frame speeds and yaw rates."""
    spread = float(speed_gt.std()) if len(speed_gt) > 1 else float("nan")
    ratio = float(speed_est.std()) / spread if spread > 0 else float("nan")
    return {"speed_corr": pearson(speed_est, speed_gt, MIN_SPEED_STD),
            "yaw_corr": pearson(yaw_est, yaw_gt, MIN_YAW_STD),
            "speed_std_ratio": ratio}


def is_constant(diagnostics: dict[str, float]) -> bool:
    """Whether the estimate's speed is (nearly) constant while the truth's varies."""
    return diagnostics["speed_std_ratio"] < CONSTANT_RATIO


class MotionCorrelation(SequenceMetric):
    """`speed_corr` and `yaw_corr` per sequence and their means over sequences (NaNs skipped), DDP-safe.

    `update(est, gt, sequence)` takes the (N, 4, 4) poses of one sequence; its per-frame speeds and yaw
    rates are the metric's rows, so a DDP gather brings every rank's sequences to every rank.
    `compute()` returns `per_sequence` (`speed_corr`, `yaw_corr`, `speed_std_ratio`) and the means
    `speed_corr`, `yaw_corr`.
    """

    ROWS = ("speed_est", "speed_gt", "yaw_est", "yaw_gt")

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "") -> None:
        if est.shape != gt.shape:
            raise ValueError(f"estimate {tuple(est.shape)} and ground truth {tuple(gt.shape)} differ in shape")
        (speed_est, yaw_est), (speed_gt, yaw_gt) = frame_motion(est), frame_motion(gt)
        self._append(sequence, {"speed_est": speed_est, "speed_gt": speed_gt, "yaw_est": yaw_est, "yaw_gt": yaw_gt})

    def compute(self) -> dict:
        data = self._gathered()
        per_sequence = {}
        for i, name in enumerate(data.names):
            rows, _ = data.of(i)
            per_sequence[name] = _diagnostics(rows["speed_est"], rows["speed_gt"], rows["yaw_est"], rows["yaw_gt"])
        out: dict = {"per_sequence": per_sequence}
        for key in ("speed_corr", "yaw_corr"):
            measured = [d[key] for d in per_sequence.values() if not math.isnan(d[key])]
            out[key] = sum(measured) / len(measured) if measured else math.nan
        return out
