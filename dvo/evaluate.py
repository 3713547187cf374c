"""`dvo evaluate`: score estimated trajectories against ground truth with the official definitions.

    dvo evaluate --gt GT --est EST --format kitti|tum [--align none|se3|sim3|scale] [--json OUT] [--plots DIR]
    dvo evaluate --gt-dir D1 --est-dir D2 --format kitti|tum [--sequences 03 04 ...] [...]

KITTI: drift `t_rel` (%) and `r_rel` (deg/100 m) as the devkit (no alignment by default), plus ATE and the
learning diagnostics `speed_corr`, `yaw_corr` (correlation of the per-frame speed and yaw rate with the
truth's, `dvo.metrics.motion`).
TUM: ATE after association (SE(3) alignment by default, as `evaluate_ate.py`) and RPE over 1 s.
With `sim3` or `scale` the estimate's translations are scaled by the fitted scale before drift and
RPE too (monocular methods). The directory form reports each sequence (files `<seq>.txt` in both
folders), the plain average of the per-sequence values and the value pooled over all segments
(KITTI) or pairs (TUM). `evaluate_kitti` / `evaluate_tum` are the same evaluation as a library.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dvo import plots
from dvo.errors import DataError
from dvo.geometry import AlignMode
from dvo.jsonfile import without_nan
from dvo.metrics.ate import AbsoluteTrajectoryError, ate_errors
from dvo.metrics.kitti import KittiDrift
from dvo.metrics.motion import MotionCorrelation
from dvo.metrics.tum import RPE_DELTA, RelativePoseError
from dvo.trajectory import MAX_DT, Trajectory, associate, read_kitti, read_tum

FORMATS = ("kitti", "tum")
DEFAULT_ALIGN = {"kitti": AlignMode.NONE, "tum": AlignMode.SE3}  # the devkit aligns nothing, the TUM tool SE(3)
AVERAGE_LABEL = "Avg (mean of sequences)"
POOLED_LABEL = {"kitti": "Pooled (all segments)", "tum": "Pooled (all pairs)"}
SINGLE = "sequence"  # the sequence name of the single-file form

Pairs = dict[str, tuple[Trajectory, Trajectory]]  # sequence -> (ground truth, estimate)


def _scales(ate: dict) -> dict[str, float]:
    """Fitted scale per sequence (1 without a scale-fitting alignment)."""
    return {name: values.get("scale", 1.0) for name, values in ate["per_sequence"].items()}


def evaluate_kitti_sequences(sequences: Pairs, align: AlignMode | str = AlignMode.NONE) -> dict:
    """KITTI drift and ATE of several sequences.

    Args:
        sequences: name -> (ground truth, estimate), with the same number of poses.
        align: alignment of each estimate (positions) before ATE; its scale also applies to drift.

    Returns:
        `{"sequences": {name: {t_rel, r_rel, n_segments, ate, speed_corr, yaw_corr, per_length, per_speed
        [, scale]}}, "average": {t_rel, r_rel, ate, speed_corr, yaw_corr}, "pooled": {t_rel, r_rel,
        n_segments, ate, per_length, per_speed}}`.
    """
    for name, (gt, est) in sequences.items():
        if len(gt) != len(est):
            raise DataError(f"sequence {name}: ground truth has {len(gt)} poses, the estimate {len(est)}")
    ate_metric, drift_metric, motion_metric = AbsoluteTrajectoryError(align), KittiDrift(), MotionCorrelation()
    for name, (gt, est) in sequences.items():
        ate_metric.update(est.positions, gt.positions, name)
        motion_metric.update(est.poses, gt.poses, name)
    ate, motion = ate_metric.compute(), motion_metric.compute()
    for name, (gt, est) in sequences.items():
        drift_metric.update(est.poses, gt.poses, name, scale=_scales(ate)[name])
    drift = drift_metric.compute()
    correlations = ("speed_corr", "yaw_corr")
    per_sequence = {name: {**drift["per_sequence"][name], **ate["per_sequence"][name],
                           **{k: motion["per_sequence"][name][k] for k in correlations}} for name in sequences}
    pooled = {k: drift[k] for k in ("t_rel", "r_rel", "n_segments", "per_length", "per_speed")}
    return {
        "sequences": per_sequence,
        "average": {**drift["average"], **ate["average"], **{k: motion[k] for k in correlations}},
        "pooled": {**pooled, "ate": ate["ate"]},
    }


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
    ate_metric, rpe_metric = AbsoluteTrajectoryError(align), RelativePoseError(delta)
    for name, (gt, est) in sequences.items():
        if gt.timestamps is None or est.timestamps is None:
            raise DataError(f"sequence {name}: TUM evaluation needs timestamps on both trajectories")
        index_gt, index_est = associate(gt.timestamps, est.timestamps, max_dt)
        if len(index_gt) < 3:
            raise DataError(
                f"sequence {name}: only {len(index_gt)} of {len(est)} estimate stamps lie within {max_dt} s "
                "of a ground-truth stamp (at least 3 are needed)"
            )
        ate_metric.update(est.positions[index_est], gt.positions[index_gt], name)
    ate = ate_metric.compute()
    for name, (gt, est) in sequences.items():
        rpe_metric.update(est.timestamps, est.poses, gt.timestamps, gt.poses, name, scale=_scales(ate)[name])
    rpe = rpe_metric.compute()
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


def _read_pair(gt_path: Path, est_path: Path, fmt: str) -> tuple[Trajectory, Trajectory]:
    read = read_kitti if fmt == "kitti" else read_tum
    gt, est = read(gt_path), read(est_path)
    if fmt == "kitti" and len(gt) != len(est):
        raise DataError(
            f"{gt_path} has {len(gt)} poses but {est_path} has {len(est)}: "
            "KITTI evaluation needs one estimated pose per ground-truth pose (line i = frame i)"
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


def _results_table(result: dict, fmt: str, directory: bool, delta: float) -> Table:
    if fmt == "kitti":
        columns = [
            ("t_rel\n[%]", "t_rel"),
            ("r_rel\n[deg/100 m]", "r_rel"),
            ("segments", "n_segments"),
            ("ATE\n[m]", "ate"),
        ]
    else:
        columns = [
            ("ATE\n[m]", "ate"),
            (f"RPE trans\n[m per {delta:g} s]", "rpe_trans"),
            ("RPE rot\n[deg]", "rpe_rot"),
            ("pairs", "n_pairs"),
        ]
    has_scale = any("scale" in v for v in result["sequences"].values())
    if has_scale:
        columns.append(("scale", "scale"))
    table = Table(title=f"{fmt.upper()} evaluation")
    table.add_column("Sequence")
    for header, _ in columns:
        table.add_column(escape(header), justify="right")

    def row(label: str, values: dict) -> None:
        cells = [_number(values.get(k), 0 if k.startswith("n_") else 4) for _, k in columns]
        table.add_row(label, *cells)

    for name, values in result["sequences"].items():
        row(name if directory else "", values)
    if directory:
        row(AVERAGE_LABEL, result["average"])
        row(POOLED_LABEL[fmt], result["pooled"])
    return table


def _motion_table(result: dict) -> Table:
    """The learning diagnostics of each KITTI sequence and their mean."""
    table = Table(title="Per-frame motion: correlation with the truth (- : not measurable)")
    for title in ("Sequence", "speed", "yaw rate"):
        table.add_column(title, justify="right")
    rows = [*result["sequences"].items(), (AVERAGE_LABEL, result["average"])]
    for name, values in rows:
        table.add_row(name, _number(values["speed_corr"], 3), _number(values["yaw_corr"], 3))
    return table


def _drift_table(rows: list[dict], key: str, header: str) -> Table:
    table = Table(title=f"Drift per {key} (pooled, bins with >= 3 segments)")
    for title in (header, "t_rel [%]", "r_rel [deg/100 m]", "segments"):
        table.add_column(escape(title), justify="right")
    for r in rows:
        table.add_row(f"{r[key]:g}", _number(r["t_rel"], 4), _number(r["r_rel"], 4), str(r["n_segments"]))
    return table


def _write_plots(folder: Path, pairs: Pairs, result: dict, fmt: str, align: AlignMode, directory: bool) -> None:
    plane = "xz" if fmt == "kitti" else "xy"
    for name, (gt, est) in pairs.items():
        prefix = f"{name}_" if directory else ""
        if fmt == "kitti":
            ref, moving = gt.positions, est.positions
        else:
            index_gt, index_est = associate(gt.timestamps, est.timestamps)
            ref, moving = gt.positions[index_gt], est.positions[index_est]
        alignment = ate_errors(moving, ref, align)[1]
        aligned = alignment.apply_points(est.positions.double())
        plots.save(plots.top_view(gt.positions, aligned, plane, title=name), folder / f"{prefix}trajectory.png")
        if fmt == "kitti":
            values = result["sequences"][name]
            plots.save(plots.drift_vs_length(values["per_length"], name), folder / f"{prefix}drift_vs_length.png")
            plots.save(plots.drift_vs_speed(values["per_speed"], name), folder / f"{prefix}drift_vs_speed.png")
    if fmt == "kitti" and directory:
        pooled = result["pooled"]
        plots.save(plots.drift_vs_length(pooled["per_length"], POOLED_LABEL[fmt]), folder / "drift_vs_length.png")
        plots.save(plots.drift_vs_speed(pooled["per_speed"], POOLED_LABEL[fmt]), folder / "drift_vs_speed.png")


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
        help="alignment of the estimate (default: none for kitti, se3 for tum)",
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
    align = AlignMode(args.align) if args.align else DEFAULT_ALIGN[args.format]
    files = _sequence_files(args) if directory else {SINGLE: (args.gt, args.est)}
    _check_outputs(args, [path for pair in files.values() for path in pair])
    pairs = {name: _read_pair(gt, est, args.format) for name, (gt, est) in files.items()}
    if args.format == "kitti":
        result = evaluate_kitti_sequences(pairs, align)
    else:
        result = evaluate_tum_sequences(pairs, align, args.max_dt, args.delta)

    console = Console()
    console.print(f"alignment: {align.value}")
    console.print(_results_table(result, args.format, directory, args.delta))
    if args.format == "kitti":
        pooled = result["pooled"]
        console.print(_motion_table(result))
        console.print(_drift_table(pooled["per_length"], "length", "length [m]"))
        console.print(_drift_table(pooled["per_speed"], "speed", "speed [m/s]"))
    if args.json:
        out = {"format": args.format, "align": align.value}
        out |= result if directory else result["sequences"][SINGLE]
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(without_nan(out), indent=2) + "\n")
    if args.plots:
        _write_plots(args.plots, pairs, result, args.format, align, directory)
    return 0
