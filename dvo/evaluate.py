"""`dvo evaluate`: score estimated trajectories against ground truth with the official definitions.

    dvo evaluate --gt GT --est EST --format kitti|tum [--align none|se3|sim3|scale] [--json OUT] [--plots DIR]
    dvo evaluate --gt-dir D1 --est-dir D2 --format kitti|tum [--sequences 03 04 ...] [...]

KITTI: drift `t_rel` (%) and `r_rel` (deg/100 m) as the devkit (no alignment by default), plus ATE and the
learning diagnostics `speed_corr`, `yaw_corr` (correlation of the per-frame speed and yaw rate with the
truth's, `dvo.core.motion`).
TUM: ATE after association (as `evaluate_ate.py`) and RPE over 1 s (SE(3) alignment by default).
`ate` is always the RMSE after an SE(3) Umeyama alignment of the evaluated estimate, as training's
`test/ate`: with `sim3` or `scale` the estimate's translations are first multiplied by the fitted scale
(for drift and RPE too: monocular methods), so with `sim3` it is the Sim(3)-aligned ATE.
The directory form reports each sequence (files `<seq>.txt` in both folders), the plain average of the
per-sequence values and the value pooled over all segments (KITTI) or pairs (TUM).
`--format` names a dataset of `dvo.datasets`: its file format, evaluation, default alignment and plot plane.
`evaluate_kitti` / `evaluate_tum` are the same evaluation as a library. Everything here is numpy
(`dvo.core`): the command imports neither torch nor, without `--plots`, matplotlib.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from dvo.core.align import MIN_POSITIONS, Alignment, AlignMode, degeneracy, umeyama
from dvo.core.association import MAX_DT, associate
from dvo.core.ate import ate_errors, ate_report
from dvo.core.kitti import LENGTHS, drift_report, segment_errors, short_path_reason
from dvo.core.motion import CORRELATIONS, frame_motion, motion_report
from dvo.core.poses import scale_translations
from dvo.core.trajectory import Trajectory
from dvo.core.tum import RPE_DELTA, rpe_errors, rpe_report
from dvo.datasets import DRIFT, PROFILES, DatasetProfile, profile
from dvo.errors import DataError
from dvo.jsonfile import without_nan
from dvo.texttable import render

FORMATS = tuple(PROFILES)  # `--format`: the dataset whose file format and official evaluation apply
SCALED = (AlignMode.SIM3, AlignMode.SCALE)  # the alignments that fit a scale
AVERAGE_LABEL = "Avg (mean of sequences)"
POOLED_LABEL = {name: p.evaluation.pooled_label for name, p in PROFILES.items()}  # the pooled row per format
SINGLE = "sequence"  # the sequence name of the single-file form
ALIGNMENT_NOTE = {
    AlignMode.NONE: "none (drift as the KITTI devkit); ATE after SE(3) alignment (Umeyama)",
    AlignMode.SE3: "se3 (rigid: drift and RPE unchanged); ATE after SE(3) alignment (Umeyama)",
    AlignMode.SIM3: "sim3 (Umeyama's scale multiplies the estimate's translations); ATE after Sim(3) alignment",
    AlignMode.SCALE: "scale (least squares about the origin, multiplies the estimate's translations); "
    "ATE after SE(3) alignment of the scaled estimate",
}

Pairs = dict[str, tuple[Trajectory, Trajectory]]  # sequence -> (ground truth, estimate), numpy or torch (CPU)
NumpyPairs = dict[str, tuple[Trajectory[np.ndarray], Trajectory[np.ndarray]]]  # as read from files


class SequenceError(DataError):
    """A sequence that cannot be evaluated; `main` names its estimate file in place of the sequence."""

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


def _read_pair(
    gt_path: Path, est_path: Path, dataset: DatasetProfile
) -> tuple[Trajectory[np.ndarray], Trajectory[np.ndarray]]:
    gt, est = dataset.trajectory.read(gt_path), dataset.trajectory.read(est_path)
    if not dataset.trajectory.timestamped and len(gt) != len(est):
        raise DataError(
            f"{gt_path} has {len(gt)} poses but {est_path} has {len(est)}: "
            f"{dataset.name.upper()} evaluation needs one estimated pose per ground-truth pose (line i = frame i)"
        )
    return gt, est


def _sequence_files(args: argparse.Namespace) -> dict[str, tuple[Path, Path]]:
    """name -> (ground-truth file, estimate file) of the directory form."""
    gt_dir, est_dir = Path(args.gt_dir), Path(args.est_dir)
    for folder in (gt_dir, est_dir):
        if not folder.is_dir():
            raise DataError(f"{folder}: not a directory")
    names = args.sequences or sorted(p.stem for p in est_dir.glob("*.txt") if (gt_dir / p.name).is_file())
    if not names:
        raise DataError(f"{est_dir}: no <sequence>.txt file that also exists in {gt_dir}")
    files = {name: (gt_dir / f"{name}.txt", est_dir / f"{name}.txt") for name in names}
    for gt_path, est_path in files.values():
        for path in (gt_path, est_path):
            if not path.is_file():
                raise DataError(f"{path}: file not found")
    return files


def _number(value: float | None, digits: int) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _results_table(result: dict, dataset: DatasetProfile, directory: bool, delta: float) -> str:
    if dataset.evaluation is DRIFT:
        columns = [("t_rel [%]", "t_rel"), ("r_rel [deg/100 m]", "r_rel"), ("segments", "n_segments"),
                   ("ATE [m]", "ate")]
    else:
        columns = [("ATE [m]", "ate"), (f"RPE trans [m per {delta:g} s]", "rpe_trans"), ("RPE rot [deg]", "rpe_rot"),
                   ("pairs", "n_pairs")]
    if any("scale" in v for v in result["sequences"].values()):
        columns.append(("scale", "scale"))

    def row(label: str, values: dict) -> list[str]:
        return [label, *(_number(values.get(k), 0 if k.startswith("n_") else 4) for _, k in columns)]

    rows = [row(name if directory else "", values) for name, values in result["sequences"].items()]
    if directory:
        rows += [row(AVERAGE_LABEL, result["average"]), row(dataset.evaluation.pooled_label, result["pooled"])]
    return render(f"{dataset.name.upper()} evaluation", ["Sequence", *(header for header, _ in columns)], rows)


def _motion_table(result: dict) -> str:
    """The learning diagnostics of each KITTI sequence and their mean."""
    rows = [*result["sequences"].items(), (AVERAGE_LABEL, result["average"])]
    return render(
        "Per-frame motion: correlation with the truth (- : not measurable)",
        ["Sequence", "speed", "yaw rate"],
        [[name, _number(values["speed_corr"], 3), _number(values["yaw_corr"], 3)] for name, values in rows],
    )


def _drift_table(rows: list[dict], key: str, header: str) -> str:
    return render(
        f"Drift per {key} (pooled, bins with >= 3 segments)",
        [header, "t_rel [%]", "r_rel [deg/100 m]", "segments"],
        [[f"{r[key]:g}", _number(r["t_rel"], 4), _number(r["r_rel"], 4), str(r["n_segments"])] for r in rows],
    )


def _drift_notes(result: dict, directory: bool) -> list[str]:
    """One `note:` line per sequence (and, in the directory form, average or pooled) without drift."""
    labelled = [(name if directory else "", v) for name, v in result["sequences"].items()]
    if directory:
        labelled += [(AVERAGE_LABEL, result["average"]), (DRIFT.pooled_label, result["pooled"])]
    return [f"note: {label + ': ' if label else ''}{v['drift_reason']}" for label, v in labelled if "drift_reason" in v]


def _write_plots(
    folder: Path,
    pairs: NumpyPairs,
    result: dict,
    dataset: DatasetProfile,
    align: AlignMode,
    directory: bool,
    max_dt: float,
) -> None:
    from dvo import plots  # matplotlib: only with --plots

    drift = dataset.evaluation is DRIFT
    for name, (gt, est) in pairs.items():
        prefix = f"{name}_" if directory else ""
        if not dataset.trajectory.timestamped:
            index_gt = index_est = np.arange(len(gt))
        else:
            assert gt.timestamps is not None and est.timestamps is not None  # TUM files have them (evaluated above)
            index_gt, index_est = associate(gt.timestamps, est.timestamps, max_dt)
        scale, _, alignment = fit_estimate(name, est.positions[index_est], gt.positions[index_gt], align)
        aligned = alignment.apply_points(scale * est.positions)
        plots.save(plots.top_view(gt.positions, aligned, dataset.plane, title=name), folder / f"{prefix}trajectory.png")
        if drift:
            values = result["sequences"][name]
            plots.save(plots.drift_vs_length(values["per_length"], name), folder / f"{prefix}drift_vs_length.png")
            plots.save(plots.drift_vs_speed(values["per_speed"], name), folder / f"{prefix}drift_vs_speed.png")
    if drift and directory:
        pooled, label = result["pooled"], dataset.evaluation.pooled_label
        plots.save(plots.drift_vs_length(pooled["per_length"], label), folder / "drift_vs_length.png")
        plots.save(plots.drift_vs_speed(pooled["per_speed"], label), folder / "drift_vs_speed.png")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dvo evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--gt", type=Path, help="ground-truth trajectory file")
    parser.add_argument("--est", type=Path, help="estimated trajectory file")
    parser.add_argument("--gt-dir", type=Path, help="folder of ground-truth files <sequence>.txt")
    parser.add_argument("--est-dir", type=Path, help="folder of estimate files <sequence>.txt")
    parser.add_argument("--sequences", nargs="+", help="sequences of the directory form (default: all in both)")
    parser.add_argument("--format", choices=FORMATS, required=True, help="kitti (3x4 poses) or tum (stamped)")
    parser.add_argument(
        "--align",
        choices=[m.value for m in AlignMode],
        help="alignment of the estimate (default: none for kitti, se3 for tum); ATE is always at least SE(3)-aligned",
    )
    parser.add_argument("--max-dt", type=_non_negative, default=MAX_DT, help="TUM association tolerance, s")
    parser.add_argument("--delta", type=_positive_float, default=RPE_DELTA, help="TUM RPE time delta, s")
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument("--plots", type=Path, help="write PNG plots into this folder")
    return parser


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _non_negative(text: str) -> float:
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def _check_outputs(args: argparse.Namespace, inputs: list[Path]) -> None:
    """Refuse outputs that would overwrite an input or cannot be written, before anything is computed."""
    sources = {p.resolve() for p in inputs}
    if args.json is not None:
        if args.json.resolve() in sources:
            raise DataError(f"{args.json}: --json is one of the input trajectories; it would be overwritten")
        if args.json.is_dir():
            raise DataError(f"{args.json}: --json is a folder; give a file name")
    if args.plots is not None and args.plots.exists() and not args.plots.is_dir():
        raise DataError(f"{args.plots}: --plots is a file; give a folder")


def main(argv: list[str]) -> int:
    """Run `dvo evaluate`; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    directory = args.gt_dir is not None or args.est_dir is not None
    if directory and (args.gt_dir is None or args.est_dir is None or args.gt or args.est):
        parser.error("the directory form needs --gt-dir and --est-dir (and no --gt/--est)")
    if not directory and (args.gt is None or args.est is None):
        parser.error("give --gt and --est, or --gt-dir and --est-dir")
    if args.sequences and not directory:
        parser.error("--sequences belongs to the directory form")
    dataset = profile(args.format)
    align = AlignMode(args.align) if args.align else dataset.evaluation.default_align
    files = _sequence_files(args) if directory else {SINGLE: (args.gt, args.est)}
    _check_outputs(args, [path for pair in files.values() for path in pair])
    pairs = {name: _read_pair(gt, est, dataset) for name, (gt, est) in files.items()}
    try:
        if dataset.evaluation is DRIFT:
            result = evaluate_kitti_sequences(pairs, align)
        else:
            result = evaluate_tum_sequences(pairs, align, args.max_dt, args.delta)
    except SequenceError as err:
        raise DataError(f"{files[err.sequence][1]}: {err.reason}") from None

    print(f"alignment: {ALIGNMENT_NOTE[align]}\n")
    print(_results_table(result, dataset, directory, args.delta))
    if dataset.evaluation is DRIFT:
        for note in _drift_notes(result, directory):
            print(note)
        print(f"\n{_motion_table(result)}")
        for key, header in (("length", "length [m]"), ("speed", "speed [m/s]")):
            if rows := result["pooled"][f"per_{key}"]:  # none under 100 m: the note says why
                print(f"\n{_drift_table(rows, key, header)}")
    if args.json:
        out = {"format": args.format, "align": align.value, "ate_alignment": ate_alignment(align).value}
        out |= result if directory else result["sequences"][SINGLE]
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(without_nan(out), indent=2) + "\n")
    if args.plots:
        _write_plots(args.plots, pairs, result, dataset, align, directory, args.max_dt)
    return 0
