"""`dvo evaluate`: score estimated trajectories against ground truth with the official definitions.

    dvo evaluate --gt GT --est EST --format kitti|tum [--align none|se3|sim3|scale] [--json OUT] [--plots DIR]
    dvo evaluate --gt-dir D1 --est-dir D2 --format kitti|tum [--sequences 03 04 ...] [...]

The evaluation is `dvo.evaluation` (KITTI drift, ATE and the learning diagnostics; TUM ATE and RPE over 1 s).
The single-file form names its sequence by the estimate's file name (`02` for `02.txt`) in the tables and the
plot; the directory form reports each sequence (files `<seq>.txt` in both folders), the plain average of the
per-sequence values and the value pooled over all segments (KITTI) or pairs (TUM).
`--format` names a dataset of `dvo.datasets`: its file format, evaluation, default alignment and plot plane.
The command imports neither torch nor, without `--plots`, matplotlib.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from dvo.cli.arguments import non_negative_float, positive_float
from dvo.core.align import AlignMode
from dvo.core.association import MAX_DT, associate
from dvo.core.trajectory import Trajectory
from dvo.core.tum import RPE_DELTA
from dvo.datasets import DRIFT, DatasetProfile, profile
from dvo.errors import DataError, UsageError
from dvo.evaluation import (
    AVERAGE_LABEL,
    FORMATS,
    NumpyPairs,
    SequenceError,
    ate_alignment,
    evaluate_kitti_sequences,
    evaluate_tum_sequences,
    fit_estimate,
)
from dvo.jsonfile import write_json
from dvo.names import check_name
from dvo.texttable import render

ALIGNMENT_NOTE = {
    AlignMode.NONE: "none (drift as the KITTI devkit); ATE after SE(3) alignment (Umeyama)",
    AlignMode.SE3: "se3 (rigid: drift and RPE unchanged); ATE after SE(3) alignment (Umeyama)",
    AlignMode.SIM3: "sim3 (Umeyama's scale multiplies the estimate's translations); ATE after Sim(3) alignment",
    AlignMode.SCALE: "scale (least squares about the origin, multiplies the estimate's translations); "
    "ATE after SE(3) alignment of the scaled estimate",
}
# How the estimate of a trajectory plot is aligned onto the ground truth (as for its ATE: `fit_estimate`).
PLOTTED_ALIGNMENT = {
    AlignMode.NONE: "SE(3)-aligned",
    AlignMode.SE3: "SE(3)-aligned",
    AlignMode.SIM3: "Sim(3)-aligned",
    AlignMode.SCALE: "scaled, SE(3)-aligned",
}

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

    rows = [row(name, values) for name, values in result["sequences"].items()]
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
        estimate = f"Estimate ({PLOTTED_ALIGNMENT[align]})"
        plots.save(plots.top_view(gt.positions, {estimate: aligned}, dataset.plane, title=name),
                   folder / f"{prefix}trajectory.png")
        if drift:
            plots.save_drift({name: result["sequences"][name]}, name, folder, prefix)
    if drift and directory:
        label = dataset.evaluation.pooled_label
        plots.save_drift({label: result["pooled"]}, label, folder)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gt", type=Path, help="ground-truth trajectory file")
    parser.add_argument("--est", type=Path, help="estimated trajectory file")
    parser.add_argument("--gt-dir", type=Path, help="folder of ground-truth files <sequence>.txt")
    parser.add_argument("--est-dir", type=Path, help="folder of estimate files <sequence>.txt")
    parser.add_argument("--sequences", nargs="+", type=check_name,
                        help="sequences of the directory form (default: all in both)")
    parser.add_argument("--format", choices=FORMATS, required=True, help="kitti (3x4 poses) or tum (stamped)")
    parser.add_argument(
        "--align",
        choices=[m.value for m in AlignMode],
        help="alignment of the estimate (default: none for kitti, se3 for tum); ATE is always at least SE(3)-aligned",
    )
    parser.add_argument("--max-dt", type=non_negative_float, default=MAX_DT, help="TUM association tolerance, s")
    parser.add_argument("--delta", type=positive_float, default=RPE_DELTA, help="TUM RPE time delta, s")
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument("--plots", type=Path, help="write PNG plots into this folder")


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


def run(args: argparse.Namespace) -> int:
    """Run `dvo evaluate`; returns the exit status."""
    directory = args.gt_dir is not None or args.est_dir is not None
    if directory and (args.gt_dir is None or args.est_dir is None or args.gt or args.est):
        raise UsageError("the directory form needs --gt-dir and --est-dir (and no --gt/--est)")
    if not directory and (args.gt is None or args.est is None):
        raise UsageError("give --gt and --est, or --gt-dir and --est-dir")
    if args.sequences and not directory:
        raise UsageError("--sequences belongs to the directory form")
    dataset = profile(args.format)
    align = AlignMode(args.align) if args.align else dataset.evaluation.default_align
    files = _sequence_files(args) if directory else {args.est.stem: (args.gt, args.est)}  # named as a sequence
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
        out |= result if directory else next(iter(result["sequences"].values()))
        write_json(args.json, out)
    if args.plots:
        _write_plots(args.plots, pairs, result, dataset, align, directory, args.max_dt)
    return 0
