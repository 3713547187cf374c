"""The paper's tables and plots from run directories and sweeps (`dvo report`, `build_report`).

Inputs are run directories (`runs/<name>/` with `results.json`) or sweep outputs (`runs/<sweep>/summary.csv`,
whose cells are run directories beside it). Each run or cell is a *method*; `--baseline` adds the outputs of
`dvo baseline --out DIR` (`<seq>.txt`, `<seq>.json`) as one more, shown as `X` where it lost track.

Written to `--out` (Markdown tables in `report.md`, each also as CSV):
* `kitti.csv`: t_rel (%) and r_rel (deg/100 m) per KITTI-like sequence and their Avg (mean of sequences),
  as the paper's KITTI tables;
* `tum.csv`: translational RPE per TUM-like sequence and Avg, as the paper's TUM table;
* `sweep-<name>.csv` for each sweep: rows = cells (grid values), columns = sequences + Avg of the main
  metric (t_rel or RPE): the ablation and sequence-length tables;
* `seeds-<name>.csv` for each sweep with a `seed` (or `seed_everything`) grid column: the cells grouped
  over seeds, mean and sample standard deviation of each Avg (t_rel, r_rel, RPE, speed and yaw correlation)
  and of the memory occupancy and attention entropy, over the cells that learned (Avg speed correlation >=
  0.8; `learned` counts them);
* `speed.csv`, `yaw.csv`: diagnostics, not metrics of the paper: per sequence, the Pearson correlation of
  the estimated and the true translation length, and yaw rate, of each frame step
  (`dvo.metrics.motion`). Near 0 means the network predicts a typical motion and ignores the images,
  whatever its drift; the baseline has no row (its scale comes from the ground truth);
* `trajectory-<seq>.png` (ground truth and every method), `drift_vs_length.png`, `drift_vs_speed.png`
  (KITTI-like sequences, pooled, every method on one figure); with `--attention`, each run's
  `attention-<run>-{temporal,channel,salience}.png` on its first test sequence. `--plot-seed S` draws only
  the cells of seed S (and methods without a seed), to keep figures of many seeds readable.

Metrics are the test values of `results.json` (else the last validation). Trajectories are the run's
`predictions/<seq>.txt`; a run without them gets them predicted from its `last.ckpt` (a `dvo test` run of
another run's checkpoint: from its `ckpt_path`) on the test split of its `config.yaml` (paths in it are
relative to the directory `dvo fit` ran in, so run the report there).
Runs may be on different datasets (the benchmark's KITTI- and TUM-layout networks): each is predicted,
diagnosed and plotted on its own test split.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import lightning as L
import numpy as np

from dvo import attention, plots, tables
from dvo.atomic import write_text
from dvo.core.stretches import stretch_error, stretches
from dvo.data.sequence import SequenceReader
from dvo.datasets import DRIFT, PROFILES, profile
from dvo.errors import DataError
from dvo.evaluation import evaluate_kitti_sequences
from dvo.geometry import inverse
from dvo.inference import (
    CONFIG_NAME,
    PIXEL_MAX,
    instantiate,
    load_module,
    predict_reader,
    run_config,
    write_prediction,
)
from dvo.lit.prediction import PREDICTIONS_DIR
from dvo.lit.run import RunDir, RunResults
from dvo.metrics.motion import motion_diagnostics
from dvo.trajectory import Trajectory, file_format
from dvo.yamlfile import read_mapping

if TYPE_CHECKING:
    import torch

LOST = "X"  # the paper's mark of a method that lost track
MISSING = tables.MISSING  # a cell without a value
AVG = "Avg"
SUMMARY_FILE = "summary.csv"  # written by `dvo sweep`
SEED_COLUMNS = ("seed", "seed_everything")  # grid columns that name a seed: cells are averaged over them
SEED_METRICS = ("t_rel", "r_rel", "rpe_trans", "speed_corr", "yaw_corr")  # per sequence, averaged
SEED_SCALARS = ("memory_occupancy", "attention_entropy", "attention_entropy_uniform")  # one value per run
MIN_STRETCH = 5  # frames: shorter lost runs of the baseline are not scored as stretches
LEARNED_CORR = 0.8  # a cell whose Avg speed correlation is lower did not learn: left out of the seed means


@dataclass
class Method:
    """One row of the tables.

    Attributes:
        label: row name.
        values: metric name -> value (`t_rel/03`, `rpe_trans/<seq>`, ...), split prefix removed.
        run: its run directory (None for the baseline).
        trajectories: folder of its `<seq>.txt` predictions.
        lost: sequences where it lost track (printed `X`).
        unmeasured: sequence -> (N,) bool, frames whose motion the baseline did not measure.
        sweep: name of the sweep it is a cell of, and its grid values.
    """

    label: str
    values: dict[str, float]
    run: RunDir | None
    trajectories: Path
    lost: set[str] = field(default_factory=set)
    sweep: str | None = None
    grid: dict[str, str] = field(default_factory=dict)
    unmeasured: dict[str, np.ndarray] = field(default_factory=dict)


def run_values(run: RunDir) -> dict[str, float]:
    """Test metrics of `results.json` (else the last validation's), without the `test/` or `val/` prefix; a
    metric without a value (null: t_rel of a sequence shorter than KITTI's 100 m segments) is nan, printed `-`."""
    if not run.results.is_file():
        raise DataError(f"{run.results}: the run has no results (did `dvo fit` / `dvo test` finish?)")
    split, values = RunResults.read(run).final()
    return {k.removeprefix(f"{split}/"): math.nan if v is None else float(v) for k, v in values.items()}


def run_method(root: Path, label: str | None = None, sweep: str | None = None,
               grid: dict[str, str] | None = None) -> Method:
    run = RunDir(root)
    return Method(label or run.name, run_values(run), run, root / PREDICTIONS_DIR, sweep=sweep, grid=grid or {})


def sweep_methods(folder: Path) -> list[Method]:
    """The cells of a sweep output folder (`summary.csv`; cells are the run directories beside the folder)."""
    with (folder / SUMMARY_FILE).open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "run" not in rows[0]:
        raise DataError(f"{folder / SUMMARY_FILE}: no cells (expected the `run` column of `dvo sweep`)")
    grid_keys = list(rows[0])[: list(rows[0]).index("run")]
    return [run_method(folder.parent / row["run"], row["run"].removeprefix(f"{folder.name}-"), folder.name,
                       {k: row[k] for k in grid_keys}) for row in rows]


def baseline_method(folder: Path, label: str) -> Method:
    """The outputs of `dvo baseline --out folder` as a method."""
    records = sorted(folder.glob("*.json"))
    if not records:
        raise DataError(f"{folder}: no <seq>.json of `dvo baseline`")
    values, lost, unmeasured = {}, set(), {}
    for path in records:
        record = json.loads(path.read_text())
        name = record["sequence"]
        unmeasured[name] = np.asarray(record.get("unmeasured", []), bool)
        for metric in ("t_rel", "r_rel", "rpe_trans", "rpe_rot", "ate"):
            value = record["metrics"].get(metric)
            if value is not None:
                values[f"{metric}/{name}"] = float(value)
        if record["lost_track"]:
            lost.add(name)
    return Method(label, values, None, folder, lost, unmeasured=unmeasured)


def collect(paths: list[Path]) -> list[Method]:
    methods = []
    for path in paths:
        if (path / SUMMARY_FILE).is_file():
            methods += sweep_methods(path)
        elif (path / "results.json").is_file():
            methods.append(run_method(path))
        else:
            raise DataError(f"{path}: neither a run directory (results.json) nor a sweep output ({SUMMARY_FILE})")
    labels = [m.label for m in methods]
    for method in methods:  # cells of two sweeps with the same grid: name them by their sweep
        if labels.count(method.label) > 1 and method.sweep:
            method.label = f"{method.sweep}/{method.label}"
    return methods


# ------------------------------------------------------------------------------------------------ tables
def sequences_of(methods: list[Method], metric: str) -> list[str]:
    return sorted({k.split("/", 1)[1] for m in methods for k in m.values if k.startswith(f"{metric}/")})


def having(methods: list[Method], metric: str) -> list[Method]:
    """The methods with a value of `metric` (or a lost track) on some sequence: a table's rows, so that
    networks of another dataset do not fill it with empty rows."""
    return [m for m in methods if sequences_of([m], metric) or m.lost & set(sequences_of(methods, metric))]


def cell(method: Method, metric: str, sequence: str) -> str | float:
    if sequence in method.lost:
        return LOST
    value = method.values.get(f"{metric}/{sequence}", math.nan)
    return MISSING if math.isnan(value) else value


def average(method: Method, metric: str, sequences: list[str]) -> str | float:
    """Mean over the sequences the method tracked (the paper's Avg row); `X` if it tracked none."""
    values = [c for c in (cell(method, metric, s) for s in sequences) if isinstance(c, float)]
    if not values:
        return LOST if method.lost else MISSING
    return sum(values) / len(values)


@dataclass
class Table:
    """A titled table: `rows` of column -> value (floats printed with 3 decimals)."""

    name: str
    title: str
    rows: list[dict[str, Any]]

    @property
    def columns(self) -> list[str]:
        """Every row's keys, in the order they first appear (rows may lack some: printed `-`)."""
        return list(dict.fromkeys(c for r in self.rows for c in r))

    def markdown(self) -> str:
        return f"## {self.title}\n\n" + tables.markdown(self.columns, self.rows)

    def write_csv(self, folder: Path) -> Path:
        return tables.write_csv(folder / f"{self.name}.csv", self.columns, self.rows)


def kitti_table(methods: list[Method]) -> Table | None:
    sequences = sequences_of(methods, "t_rel")
    if not sequences:
        return None
    rows = []
    for m in having(methods, "t_rel"):
        row: dict[str, Any] = {"Method": m.label}
        for name in [*sequences, AVG]:
            for metric in ("t_rel", "r_rel"):
                row[f"{name} {metric}"] = average(m, metric, sequences) if name == AVG else cell(m, metric, name)
        rows.append(row)
    return Table("kitti", "KITTI: t_rel (%) and r_rel (deg/100 m) per sequence", rows)


def sequence_table(name: str, title: str, methods: list[Method], metric: str) -> Table | None:
    """Rows = methods, columns = the sequences that have `metric`, and their Avg."""
    sequences = sequences_of(methods, metric)
    if not sequences:
        return None
    rows = [{"Method": m.label, **{s: cell(m, metric, s) for s in sequences}, AVG: average(m, metric, sequences)}
            for m in having(methods, metric)]
    return Table(name, title, rows)


def tum_table(methods: list[Method]) -> Table | None:
    return sequence_table("tum", "TUM RGB-D: translational RPE (m/s) per sequence", methods, "rpe_trans")


def sweep_tables(methods: list[Method]) -> list[Table]:
    """One table per sweep: its cells against the sequences of the main metric, with the Avg."""
    tables = []
    for sweep in dict.fromkeys(m.sweep for m in methods if m.sweep):
        cells = [m for m in methods if m.sweep == sweep]
        for dataset in PROFILES.values():
            metric = dataset.main_metric
            sequences = sequences_of(cells, metric)
            if not sequences:
                continue
            rows = [{**m.grid, "run": m.label, **{s: cell(m, metric, s) for s in sequences},
                     AVG: average(m, metric, sequences)} for m in cells]
            suffix = "" if dataset.evaluation is DRIFT else f"-{dataset.name}"  # sweep-<name>.csv: KITTI drift
            tables.append(Table(f"sweep-{sweep}{suffix}", f"Sweep {sweep}: {metric} per sequence", rows))
    return tables


def seed_of(method: Method) -> str | None:
    """The method's seed grid value, or None if its sweep has no seed column."""
    return next((method.grid[c] for c in SEED_COLUMNS if c in method.grid), None)


def learned(method: Method) -> bool | None:
    """Whether the cell's network reads motion: its Avg speed correlation >= `LEARNED_CORR` (None without one)."""
    corr = average(method, "speed_corr", sequences_of([method], "speed_corr"))
    return corr >= LEARNED_CORR if isinstance(corr, float) else None


def seed_tables(methods: list[Method]) -> list[Table]:
    """Per sweep with a seed column: cells grouped by their other grid values, mean and std of each Avg over
    the cells that learned (`learned`; all cells when none has a speed correlation), and of the scalars
    `SEED_SCALARS`. `learned` counts them ("2/3"); a group where none learned gets the means of all its cells
    and `learned` "0/3". `paired` columns: the difference of each group's main metric from the first group's,
    seed by seed (cells of one seed share the window order and augmentation, so the seed's effect cancels),
    mean and std over the seeds where both learned."""
    tables = []
    for sweep in dict.fromkeys(m.sweep for m in methods if m.sweep and seed_of(m) is not None):
        groups: dict[tuple, list[Method]] = {}
        for m in methods:
            if m.sweep == sweep:
                groups.setdefault(tuple((k, v) for k, v in m.grid.items() if k not in SEED_COLUMNS), []).append(m)
        rows = []
        first = next(iter(groups.values()))
        for key, cells in groups.items():
            verdicts = [learned(m) for m in cells]
            row: dict[str, Any] = {**dict(key), "seeds": len(cells)}
            if any(v is not None for v in verdicts):
                row["learned"] = f"{sum(v is True for v in verdicts)}/{len(cells)}"
            counted = [m for m, v in zip(cells, verdicts, strict=True) if v] or cells
            for metric in SEED_METRICS:
                sequences = sequences_of(counted, metric)
                if sequences:
                    _mean_std(row, metric, [average(m, metric, sequences) for m in counted])
            for metric in SEED_SCALARS:
                if any(metric in m.values for m in counted):
                    _mean_std(row, metric, [m.values.get(metric, math.nan) for m in counted])
            if cells is not first:
                _paired(row, first, cells)
            rows.append(row)
        tables.append(Table(f"seeds-{sweep}", f"Sweep {sweep} over seeds: mean and std of the Avg", rows))
    return tables


def _paired(row: dict[str, Any], reference: list[Method], cells: list[Method]) -> None:
    """`row[paired <metric> mean/std]`: the cells' main-metric Avg minus the reference cell of the same seed."""
    metric = next((p.main_metric for p in PROFILES.values() if sequences_of(cells + reference, p.main_metric)), None)
    if metric is None:
        return
    sequences = sequences_of(cells + reference, metric)
    by_seed = {seed_of(m): average(m, metric, sequences) for m in reference if learned(m) is not False}
    deltas = [value - paired for m in cells if learned(m) is not False and seed_of(m) in by_seed
              and isinstance(value := average(m, metric, sequences), float)
              and isinstance(paired := by_seed[seed_of(m)], float)]
    _mean_std(row, f"paired {metric}", deltas)


def _mean_std(row: dict[str, Any], metric: str, values: list[Any]) -> None:
    """`row[metric mean]`, `row[metric std]` over the finite floats of `values` (`-` where too few)."""
    numbers = [v for v in values if isinstance(v, float) and not math.isnan(v)]
    row[f"{metric} mean"] = statistics.fmean(numbers) if numbers else MISSING
    row[f"{metric} std"] = statistics.stdev(numbers) if len(numbers) > 1 else MISSING


def add_motion_correlation(method: Method, readers: list[SequenceReader]) -> None:
    """`speed_corr/<seq>` and `yaw_corr/<seq>` of a run on its test sequences `readers`."""
    for reader in readers:
        if reader.poses is not None and (estimate := read_estimate(method, reader)) is not None:
            gt = relative_to_first(Trajectory(reader.poses, reader.timestamps))
            diagnostics = motion_diagnostics(estimate.poses, gt.poses)
            for key in ("speed_corr", "yaw_corr"):
                method.values[f"{key}/{reader.name}"] = diagnostics[key]


def motion_tables(methods: list[Method]) -> list[Table]:
    runs = [m for m in methods if m.run is not None]
    tables = [sequence_table("speed", "Diagnostic: correlation of estimated and true per-frame translation length",
                             runs, "speed_corr"),
              sequence_table("yaw", "Diagnostic: correlation of estimated and true per-frame yaw rate", runs,
                             "yaw_corr")]
    return [t for t in tables if t is not None]


def stretch_tables(methods: list[Method], readers: list[SequenceReader]) -> list[Table]:
    """`stretches`: per method, the errors over the baseline's lost stretches (`dvo.core.stretches`) of the
    sequences it has, their mean, and on how many it beats the baseline; `stretch-errors`: every stretch."""
    baseline = next((m for m in methods if m.unmeasured), None)
    if baseline is None:
        return []
    rows, summary = [], []
    found = {r.name: r for r in readers if r.name in baseline.unmeasured and r.poses is not None}
    spans = {name: stretches(baseline.unmeasured[name], MIN_STRETCH) for name in found}
    scores: dict[str, list[dict[str, float]]] = {}
    for method in methods:
        for name, reader in found.items():
            if (estimate := read_estimate(method, reader)) is None or not spans[name]:
                continue
            assert reader.poses is not None  # `found`: the readers with poses
            gt = relative_to_first(Trajectory(reader.poses, reader.timestamps)).as_numpy().poses
            for first, last in spans[name]:
                error = stretch_error(estimate.as_numpy().poses, gt, first, last)
                rows.append({"method": method.label, "sequence": name, "frames": f"{first}-{last}", **error})
                scores.setdefault(method.label, []).append(error)
    reference = [e["trans_pct"] for e in scores.get(baseline.label, [])]
    for label, errors in scores.items():
        row: dict[str, Any] = {"method": label, "stretches": len(errors),
                               "trans_pct mean": statistics.fmean(e["trans_pct"] for e in errors),
                               "rot_deg mean": statistics.fmean(e["rot_deg"] for e in errors)}
        row["better than baseline"] = MISSING
        if label != baseline.label and len(reference) == len(errors):
            wins = sum(e["trans_pct"] < r for e, r in zip(errors, reference, strict=True))
            row["better than baseline"] = f"{wins}/{len(errors)}"
        summary.append(row)
    if not summary:
        return []
    title = f"Over the baseline's lost stretches (>= {MIN_STRETCH} frames): motion error from the frame before"
    return [Table("stretches", title, summary), Table("stretch-errors", "Every lost stretch", rows)]


def relative_to_first(trajectory: Trajectory[torch.Tensor]) -> Trajectory[torch.Tensor]:
    """The trajectory expressed in the frame of its first pose (the origin of the predictions)."""
    return Trajectory(inverse(trajectory.poses[0]) @ trajectory.poses, trajectory.timestamps)


def splits_of(runs: list[Method]) -> dict[str, list[SequenceReader]]:
    """Each run's test sequences by label, from the datamodule of its `config.yaml`; runs with the same
    data configuration share the readers."""
    by_data: dict[str, list[SequenceReader]] = {}
    out = {}
    for method in runs:
        assert method.run is not None  # `runs`: the methods with a run
        raw = run_config(method.run.last_checkpoint)
        key = json.dumps(raw["data"], sort_keys=True)
        if key not in by_data:
            by_data[key] = instantiate(raw, "data", L.LightningDataModule).sequences("test")
        out[method.label] = by_data[key]
    return out


def checkpoint_of(run: RunDir) -> Path:
    """The weights a run's trajectories come from: its `last.ckpt`, or the `ckpt_path` of a `dvo test` run
    that evaluated another run's checkpoint (e.g. on another test set)."""
    if run.last_checkpoint.is_file():
        return run.last_checkpoint
    if given := read_mapping(run.root / CONFIG_NAME).get("ckpt_path"):
        return Path(given)
    raise DataError(f"{run.root}: no checkpoints/last.ckpt and no ckpt_path in its {CONFIG_NAME}: no weights to "
                    "predict from (an untrained `dvo test` run?)")


def ensure_predictions(method: Method, readers: list[SequenceReader]) -> None:
    """Predict the run's test sequences from its last.ckpt where `predictions/<seq>.txt` is missing."""
    missing = [r for r in readers if not (method.trajectories / f"{r.name}.txt").is_file()]
    if not missing:
        return
    assert method.run is not None  # called for runs only
    module = load_module(checkpoint_of(method.run))
    for reader in missing:
        prediction = predict_reader(module, reader)
        write_prediction(method.trajectories, reader.name, prediction, file_format("auto", reader.dataset))


def write_attention(method: Method, reader: SequenceReader, folder: Path) -> dict[str, Path]:
    """The attention pictures of a run on `reader` (temporal, channel, salience of the first window)."""
    assert method.run is not None  # called for runs only
    module = load_module(method.run.last_checkpoint)
    prediction = predict_reader(module, reader, attention=True)
    assert prediction.attention is not None  # recorded with attention=True
    T = module.eval_seq_len
    window = reader.frames(range(min(T, len(reader)))).float() / PIXEL_MAX
    return attention.write_pictures(folder, prediction.attention.record, module.network, window,
                                    prefix=f"attention-{method.label}-")


def read_estimate(method: Method, reader: SequenceReader) -> Trajectory[torch.Tensor] | None:
    """The method's trajectory of the sequence relative to its first frame, None if it has none."""
    path = method.trajectories / f"{reader.name}.txt"
    if not path.is_file():
        return None
    estimate = profile(reader.dataset).trajectory.read_tensors(path)
    if len(estimate) != len(reader):
        raise DataError(f"{path}: {len(estimate)} poses for the {len(reader)} frames of sequence {reader.name}")
    return relative_to_first(estimate)


def write_plots(methods: list[Method], readers: list[SequenceReader], folder: Path) -> list[Path]:
    """Trajectories per sequence and pooled drift against length and speed, every method on each figure."""
    paths: list[Path] = []
    pairs: dict[str, dict[str, tuple[Trajectory[torch.Tensor], Trajectory[torch.Tensor]]]]
    pairs = {m.label: {} for m in methods}
    for reader in readers:
        if reader.poses is None:
            continue
        gt = relative_to_first(Trajectory(reader.poses, reader.timestamps))
        estimates = {m.label: est for m in methods if (est := read_estimate(m, reader)) is not None}
        if not estimates:
            continue
        figure = plots.top_view(gt.positions, {label: est.positions for label, est in estimates.items()},
                                profile(reader.dataset).plane, reader.name)
        paths.append(plots.save(figure, folder / f"trajectory-{reader.name}.png"))
        if profile(reader.dataset).evaluation is DRIFT:
            for label, est in estimates.items():
                pairs[label][reader.name] = (gt, est)
    pooled = {label: evaluate_kitti_sequences(p)["pooled"] for label, p in pairs.items() if p}
    if pooled:
        paths += plots.save_drift(pooled, DRIFT.pooled_label, folder)
    return paths


# ------------------------------------------------------------------------------------------------- report
def build_report(paths: list[Path], out: Path, baseline: Path | None = None, baseline_label: str = "baseline",
                 with_attention: bool = False, plot_seed: str | None = None) -> Path:
    """Write every table and plot into `out`; returns `out/report.md`."""
    methods = collect(paths)
    if baseline is not None:
        methods.append(baseline_method(baseline, baseline_label))
    out.mkdir(parents=True, exist_ok=True)
    runs = [m for m in methods if m.run is not None]
    splits = splits_of(runs)  # runs on different datasets (the KITTI and TUM layouts) in one report
    for method in runs:
        ensure_predictions(method, splits[method.label])
        add_motion_correlation(method, splits[method.label])
    readers = list({(r.dataset, r.name): r for split in splits.values() for r in split}.values())
    tables = [t for t in (kitti_table(methods), tum_table(methods)) if t is not None] + motion_tables(methods)
    tables += sweep_tables(methods) + seed_tables(methods) + stretch_tables(methods, readers)
    plotted = [m for m in methods if plot_seed is None or seed_of(m) in (None, plot_seed)]
    pictures = write_plots(plotted, readers, out)
    if with_attention:
        for method in runs:
            pictures += list(write_attention(method, splits[method.label][0], out).values())
    lines = ["# dvo report", "", f"Methods: {', '.join(m.label for m in methods)}.", ""]
    for table in tables:
        table.write_csv(out)
        lines += [table.markdown(), f"CSV: [{table.name}.csv]({table.name}.csv)", ""]
    lines += ["## Plots", ""] + [f"![{p.stem}]({p.name})" for p in pictures]
    return write_text(out / "report.md", "\n".join(lines) + "\n")
