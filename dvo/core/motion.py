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

from dvo.core.poses import relative_poses, rotation_angle, rotation_vector
from dvo.core.stats import mean_measured, pearson
from dvo.core.tum import RPE_DELTA, rpe_errors, rpe_summary

YAW_AXIS = 1  # camera y: the vertical axis of KITTI's and TUM's camera frames
MIN_SPEED_STD = 1e-3  # m per frame: the truth's speed must vary at least this much for speed_corr
MIN_YAW_STD = 1e-3  # rad per frame (0.06 deg): the truth must turn at least this much for yaw_corr
CONSTANT_RATIO = 0.05  # an estimate whose speed varies less than this share of the truth's is "constant"
CORRELATIONS = ("speed_corr", "yaw_corr")
MIN_TURN_DEG = 5.0  # the truth must turn at least this much (degrees in all) for a turn ratio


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


FOOTAGE_FIGURES = ("speed_ratio", "speed_spread", "gt_speed_spread", "turn_deg", "gt_turn_deg", "turn_ratio",
                   "rotation_ratio", "rot_corr", "yaw_corr", "speed_corr", "rpe_trans", "rpe_rot")


def footage_figures(est: np.ndarray, gt: np.ndarray, stamps: np.ndarray) -> dict[str, float]:
    """How far an estimate of real footage is from the truth, in the units a user reads a trajectory in.

    Per-frame speed s = ||t|| of each frame step, yaw rate y (rotation about the camera's vertical axis),
    rotation angle a (the step's whole rotation); sums over the sequence give the total turn and rotation.

    * `speed_ratio`: mean(s_est) / mean(s_gt) (1 = the right speed in metres, no scale taken from the truth);
    * `speed_spread`, `gt_speed_spread`: std(s) / mean(s) of the estimate and of the truth;
    * `turn_deg`, `gt_turn_deg`: sum of y (signed, degrees); `turn_ratio` their ratio (nan when the truth turns
      less than `MIN_TURN_DEG`: a straight road has no turn to scale);
    * `rotation_ratio`: sum(a_est) / sum(a_gt), the share of the rotation read (hand-held footage);
    * `rot_corr`, `yaw_corr`, `speed_corr`: Pearson correlation of a, y and s with the truth's;
    * `rpe_trans` (m/s), `rpe_rot` (deg/s): the TUM tools' RPE over `RPE_DELTA` s, no alignment.

    Args:
        est, gt: (N, 4, 4) camera-to-world poses of the same N frames.
        stamps: (N,) seconds of the frames.
    """
    est, gt = np.asarray(est, dtype=np.float64), np.asarray(gt, dtype=np.float64)
    if est.shape != gt.shape or len(est) < 2:
        raise ValueError(f"estimate {est.shape} and ground truth {gt.shape}: need the same N >= 2 poses")
    (s_est, y_est), (s_gt, y_gt) = frame_motion(est), frame_motion(gt)
    a_est, a_gt = rotation_angle(relative_poses(est)), rotation_angle(relative_poses(gt))
    turn, gt_turn = math.degrees(float(y_est.sum())), math.degrees(float(y_gt.sum()))
    errors = rpe_errors(stamps, est, stamps, gt, RPE_DELTA)
    rpe = rpe_summary(errors.trans, errors.rot)
    return {"speed_ratio": _ratio(s_est.mean(), s_gt.mean()), "speed_spread": _ratio(np.std(s_est), s_est.mean()),
            "gt_speed_spread": _ratio(np.std(s_gt), s_gt.mean()), "turn_deg": turn, "gt_turn_deg": gt_turn,
            "turn_ratio": turn / gt_turn if abs(gt_turn) >= MIN_TURN_DEG else math.nan,
            "rotation_ratio": _ratio(a_est.sum(), a_gt.sum()),
            "rot_corr": pearson(a_est, a_gt, MIN_YAW_STD), "yaw_corr": pearson(y_est, y_gt, MIN_YAW_STD),
            "speed_corr": pearson(s_est, s_gt, MIN_SPEED_STD),
            "rpe_trans": rpe["rpe_trans"] / RPE_DELTA, "rpe_rot": rpe["rpe_rot"] / RPE_DELTA}


def _ratio(a: float, b: float) -> float:
    """a / b, nan when b is not positive."""
    return float(a / b) if b > 0 else math.nan
