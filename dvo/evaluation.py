"""The official evaluation of whole trajectories, numpy only (`dvo.core`): what `dvo evaluate` prints.

KITTI: drift `t_rel` (%) and `r_rel` (deg/100 m) as the devkit (no alignment by default), plus ATE and the
learning diagnostics `speed_corr`, `yaw_corr` (correlation of the per-frame speed and yaw rate with the
truth's, `dvo.core.motion`).
TUM: ATE after association (as `evaluate_ate.py`) and RPE over 1 s (SE(3) alignment by default).
`ate` is always the RMSE after an SE(3) Umeyama alignment of the evaluated estimate, as training's
`test/ate`: with `sim3` or `scale` the estimate's translations are first multiplied by the fitted scale
(for drift and RPE too: monocular methods), so with `sim3` it is the Sim(3)-aligned ATE.
`evaluate_*_sequences` report each sequence, the plain average of the per-sequence values and the value
pooled over all segments (KITTI) or pairs (TUM); `evaluate_kitti` / `evaluate_tum` one sequence.
Nothing here imports torch.
"""

from __future__ import annotations

import numpy as np

from dvo.core.align import MIN_POSITIONS, Alignment, AlignMode, degeneracy, umeyama
from dvo.core.association import MAX_DT, associate
from dvo.core.ate import ate_errors, ate_report
from dvo.core.kitti import LENGTHS, drift_report, segment_errors, short_path_reason
from dvo.core.motion import CORRELATIONS, frame_motion, motion_report
from dvo.core.poses import scale_translations
from dvo.core.trajectory import Trajectory
from dvo.core.tum import RPE_DELTA, rpe_errors, rpe_report
from dvo.datasets import PROFILES
from dvo.errors import DataError

FORMATS = tuple(PROFILES)  # `--format`: the dataset whose file format and official evaluation apply
SCALED = (AlignMode.SIM3, AlignMode.SCALE)  # the alignments that fit a scale
AVERAGE_LABEL = "Avg (mean of sequences)"
POOLED_LABEL = {name: p.evaluation.pooled_label for name, p in PROFILES.items()}  # the pooled row per format
SINGLE = "sequence"  # the sequence name of the single-file form

Pairs = dict[str, tuple[Trajectory, Trajectory]]  # sequence -> (ground truth, estimate), numpy or torch (CPU)
NumpyPairs = dict[str, tuple[Trajectory[np.ndarray], Trajectory[np.ndarray]]]  # as read from files


class SequenceError(DataError):
    """A sequence that cannot be evaluated (`dvo evaluate` names its estimate file in place of the sequence)."""

    def __init__(self, sequence: str, reason: str) -> None:
        self.sequence, self.reason = sequence, reason
        super().__init__(f"sequence {sequence}: {reason}")


def ate_alignment(align: AlignMode) -> AlignMode:
    """The alignment behind `ate`: Sim(3) with `sim3`, else SE(3) (of the scaled estimate with `scale`)."""
    return AlignMode.SIM3 if align is AlignMode.SIM3 else AlignMode.SE3


def fit_estimate(
    sequence: str, est: np.ndarray, gt: np.ndarray, align: AlignMode
) -> tuple[float, np.ndarray, Alignment]:
    """The estimate's scale under `align` and its ATE position errors.

    The errors follow the SE(3) alignment of the scaled estimate onto the ground truth; for `sim3` that is
    the Sim(3) alignment itself (the rotation does not depend on the scale).

    Args:
        sequence: named in the error.
        est: (N, 3) estimated positions, associated with
        gt: (N, 3) ground-truth positions.
        align: the alignment option.

    Returns:
        The scale (1 without a fitted one), (N,) errors in metres, and the SE(3) alignment of `scale * est`.

    Raises:
        SequenceError: the alignment is undefined (`dvo.core.align.degeneracy`).
    """
    for mode in dict.fromkeys((align, AlignMode.SE3)):
        if (reason := degeneracy(est, gt, mode)) is not None:
            raise SequenceError(sequence, f"cannot align the estimate ({mode.value}): {reason}")
    scale = umeyama(est, gt, align).s
    return scale, *ate_errors(scale * est, gt, AlignMode.SE3)


def _with_drift_reasons(result: dict, gt_positions: dict[str, np.ndarray]) -> dict:
    """`drift_reason` beside every null t_rel of `result` (the reply of `evaluate_kitti_sequences`)."""
    undefined = []
    for name, values in result["sequences"].items():
        if values["n_segments"] == 0:
            values["drift_reason"] = short_path_reason(gt_positions[name])
            undefined.append(name)
    if undefined:
        result["average"]["drift_reason"] = f"t_rel/r_rel are undefined for {', '.join(undefined)}"
    if len(undefined) == len(result["sequences"]):
        result["pooled"]["drift_reason"] = f"no sequence has a ground-truth path longer than {LENGTHS[0]:g} m"
    return result


def evaluate_kitti_sequences(sequences: Pairs, align: AlignMode | str = AlignMode.NONE) -> dict:
    """KITTI drift, ATE and motion correlations of several sequences.

    Args:
        sequences: name -> (ground truth, estimate), with the same number of poses.
        align: alignment of each estimate (positions); its scale also applies to drift. `ate` follows an
            SE(3) alignment whatever `align` (see `fit_estimate`).

    Returns:
        `{"sequences": {name: {t_rel, r_rel, n_segments, ate, n_positions, speed_corr, yaw_corr, per_length,
        per_speed[, scale][, drift_reason]}}, "average": {t_rel, r_rel, ate, speed_corr, yaw_corr
        [, drift_reason]}, "pooled": {t_rel, r_rel, n_segments, ate, per_length, per_speed[, drift_reason]}}`;
        `drift_reason` says why t_rel and r_rel are nan.
    """
    align = AlignMode(align)
    segments, errors, scales, motion, gt_positions = {}, {}, {}, {}, {}
    for name, pair in sequences.items():
        gt, est = (t.as_numpy() for t in pair)
        if len(gt) != len(est):
            raise SequenceError(name, f"ground truth has {len(gt)} poses, the estimate {len(est)}")
        scale, errors[name], _ = fit_estimate(name, est.positions, gt.positions, align)
        scales[name] = np.array([scale])
        segments[name] = segment_errors(scale_translations(est.poses, scale), gt.poses)
        (speed_est, yaw_est), (speed_gt, yaw_gt) = frame_motion(est.poses), frame_motion(gt.poses)
        motion[name] = (speed_est, speed_gt, yaw_est, yaw_gt)
        gt_positions[name] = gt.positions
    drift, correlations = drift_report(segments), motion_report(motion)
    ate = ate_report(errors, scales if align in SCALED else None)
    per_sequence = {
        name: {**drift["per_sequence"][name], **ate["per_sequence"][name],
               **{k: correlations["per_sequence"][name][k] for k in CORRELATIONS}}
        for name in sequences
    }
    pooled = {k: drift[k] for k in ("t_rel", "r_rel", "n_segments", "per_length", "per_speed")}
    result = {
        "sequences": per_sequence,
        "average": {**drift["average"], **ate["average"], **{k: correlations[k] for k in CORRELATIONS}},
        "pooled": {**pooled, "ate": ate["ate"]},
    }
    return _with_drift_reasons(result, gt_positions)


def evaluate_kitti(gt: Trajectory, est: Trajectory, align: AlignMode | str = AlignMode.NONE) -> dict:
    """KITTI drift and ATE of one sequence: `{t_rel, r_rel, n_segments, ate, per_length, per_speed[, scale]}`."""
    return evaluate_kitti_sequences({SINGLE: (gt, est)}, align)["sequences"][SINGLE]


def evaluate_tum_sequences(
    sequences: Pairs, align: AlignMode | str = AlignMode.SE3, max_dt: float = MAX_DT, delta: float = RPE_DELTA
) -> dict:
    """TUM ATE and RPE of several sequences.

    Args:
        sequences: name -> (ground truth, estimate), both with timestamps.
        align: alignment before ATE (`se3` as `evaluate_ate.py`, `sim3` for monocular estimates);
            its scale also applies to RPE.
        max_dt: association tolerance, seconds.
        delta: RPE time delta, seconds.

    Returns:
        `{"sequences": {name: {ate, n_positions, rpe_trans, rpe_rot, n_pairs[, scale]}},
        "average": {ate, rpe_trans, rpe_rot}, "pooled": {ate, n_positions, rpe_trans, rpe_rot, n_pairs}}`.
    """
    align = AlignMode(align)
    errors, scales, rpe_rows = {}, {}, {}
    for name, pair in sequences.items():
        gt, est = (t.as_numpy() for t in pair)
        if gt.timestamps is None or est.timestamps is None:
            raise SequenceError(name, "TUM evaluation needs timestamps on both trajectories")
        index_gt, index_est = associate(gt.timestamps, est.timestamps, max_dt)
        if len(index_gt) < MIN_POSITIONS:
            raise SequenceError(
                name, f"only {len(index_gt)} of {len(est)} estimate stamps lie within {max_dt} s of a ground-truth "
                f"stamp (at least {MIN_POSITIONS} are needed)"
            )
        scale, errors[name], _ = fit_estimate(name, est.positions[index_est], gt.positions[index_gt], align)
        scales[name] = np.array([scale])
        sequence_rpe = rpe_errors(est.timestamps, est.poses, gt.timestamps, gt.poses, delta, scale)
        rpe_rows[name] = (sequence_rpe.trans, sequence_rpe.rot)
    ate, rpe = ate_report(errors, scales if align in SCALED else None), rpe_report(rpe_rows)
    per_sequence = {name: {**ate["per_sequence"][name], **rpe["per_sequence"][name]} for name in sequences}
    pooled = {k: ate[k] for k in ("ate", "n_positions")} | {k: rpe[k] for k in ("rpe_trans", "rpe_rot", "n_pairs")}
    return {"sequences": per_sequence, "average": {**ate["average"], **rpe["average"]}, "pooled": pooled}


def evaluate_tum(
    gt: Trajectory,
    est: Trajectory,
    align: AlignMode | str = AlignMode.SE3,
    max_dt: float = MAX_DT,
    delta: float = RPE_DELTA,
) -> dict:
    """TUM ATE and RPE of one sequence: `{ate, n_positions, rpe_trans, rpe_rot, n_pairs[, scale]}`."""
    return evaluate_tum_sequences({SINGLE: (gt, est)}, align, max_dt, delta)["sequences"][SINGLE]

