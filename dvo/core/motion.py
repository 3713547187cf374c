"""Learning diagnostics: does an estimated trajectory follow the true motion frame by frame?

A falling loss or a moderate drift can come from a network that predicts one typical motion for every
frame. These diagnostics compare the per-frame motion of an estimate with the truth:

* `speed_corr`: Pearson correlation of the translation length ||t|| of each frame step;
* `yaw_corr`: Pearson correlation of the yaw rate, the rotation about the camera's vertical axis (y,
  pointing down in the KITTI and TUM camera frames): component y of the rotation vector of each step;
* `speed_std_ratio`: std of the estimated speeds over std of the true ones; near 0 the estimate is (nearly)
  constant whatever the images (`is_constant`).

A correlation is nan ("not measurable") when the estimate is exactly constant or the truth varies less than
`MIN_SPEED_STD` / `MIN_YAW_STD` (a straight sequence has no yaw rate to follow: its tiny numerical wobble
would give a meaningless correlation); means over sequences skip nans.
"""

from __future__ import annotations

import math

import numpy as np

from dvo.core.poses import relative_poses, rotation_vector
from dvo.core.stats import mean_measured, pearson

YAW_AXIS = 1  # camera y: the vertical axis of KITTI's and TUM's camera frames
MIN_SPEED_STD = 1e-3  # m per frame: the truth's speed must vary at least this much for speed_corr
MIN_YAW_STD = 1e-3  # rad per frame (0.06 deg): the truth must turn at least this much for yaw_corr
CONSTANT_RATIO = 0.05  # an estimate whose speed varies less than this share of the truth's is "constant"
CORRELATIONS = ("speed_corr", "yaw_corr")


def frame_motion(T_w_c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed and yaw rate of each frame step of a trajectory.

    Args:
        T_w_c: (N, 4, 4) poses.

    Returns:
        (N-1,) translation lengths (m per frame) and (N-1,) yaw angles (rad per frame), float64.
    """
    rel = relative_poses(T_w_c)
    return np.linalg.norm(rel[:, :3, 3], axis=-1), rotation_vector(rel[:, :3, :3])[:, YAW_AXIS]


def diagnostics(speed_est: np.ndarray, speed_gt: np.ndarray, yaw_est: np.ndarray,
                yaw_gt: np.ndarray) -> dict[str, float]:
    """`speed_corr`, `yaw_corr` and `speed_std_ratio` from the (n,) per-frame speeds and yaw rates."""
    spread = float(np.std(speed_gt, ddof=1)) if len(speed_gt) > 1 else math.nan
    ratio = float(np.std(speed_est, ddof=1)) / spread if spread > 0 else math.nan
    return {"speed_corr": pearson(speed_est, speed_gt, MIN_SPEED_STD),
            "yaw_corr": pearson(yaw_est, yaw_gt, MIN_YAW_STD),
            "speed_std_ratio": ratio}


def motion_diagnostics(est: np.ndarray, gt: np.ndarray) -> dict[str, float]:
    """`speed_corr`, `yaw_corr` and `speed_std_ratio` of an estimate against the truth.

    Args:
        est, gt: (N, 4, 4) poses of the same frames.
    """
    est, gt = np.asarray(est, dtype=np.float64), np.asarray(gt, dtype=np.float64)
    if est.shape != gt.shape:
        raise ValueError(f"estimate {est.shape} and ground truth {gt.shape} differ in shape")
    (speed_est, yaw_est), (speed_gt, yaw_gt) = frame_motion(est), frame_motion(gt)
    return diagnostics(speed_est, speed_gt, yaw_est, yaw_gt)


def is_constant(diagnostics: dict[str, float]) -> bool:
    """Whether the estimate's speed is (nearly) constant while the truth's varies."""
    return diagnostics["speed_std_ratio"] < CONSTANT_RATIO


def motion_report(per_sequence: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]) -> dict:
    """Diagnostics of several sequences, sequence -> (speed_est, speed_gt, yaw_est, yaw_gt) per frame.

    Returns:
        `{"per_sequence": {name: diagnostics}, "speed_corr", "yaw_corr"}`, the means over the sequences where
        they are measurable.
    """
    summaries = {name: diagnostics(*rows) for name, rows in per_sequence.items()}
    return {"per_sequence": summaries, **{k: mean_measured([d[k] for d in summaries.values()]) for k in CORRELATIONS}}
