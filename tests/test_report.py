"""`dvo report` on a real 2-cell ablation sweep (4 training steps a cell) with the classic baseline."""

import csv
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from dvo import plots
from dvo.cli import main as dvo
from dvo.errors import DataError
from dvo.report import LOST, Method, average, build_report, collect, kitti_table, seed_tables
from tests.conftest import DEMO_CONFIG

FRAMES = 150  # > 100 m of car motion: KITTI drift has segments


def _tiny_sweep(folder: Path, name: str, data: dict[str, str], modes: list[str], extra: tuple[str, ...] = ()) -> Path:
    """`runs/<name>/` of `dvo sweep` over the network modes, 4 training steps a cell, on `data`."""
    args = [arg for key, value in data.items() for arg in (f"--data.init_args.{key}", value.replace("'", ""))]
    args += ["--data.init_args.seq_len", "5", "--model.init_args.network.init_args.width", "0.0625",
             "--trainer.max_steps", "4", "--trainer.val_check_interval", "4", "--wandb", "false",
             "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false", *extra]
    spec = {"name": name, "configs": [str(DEMO_CONFIG)], "args": args,
            "grid": {"model.init_args.network.init_args.mode": modes},
            "labels": {"model.init_args.network.init_args.mode": "mode="}, "test": False}
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(spec))
    assert dvo(["sweep", str(folder / f"{name}.yaml"), "--runs-dir", str(folder / "runs")]) == 0
    return folder / "runs" / name


@pytest.fixture(scope="module")
def swept(tiny_synthetic: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`runs/ablation/` of `dvo sweep` over mode in (full, no_temporal)."""
    data = {**tiny_synthetic, "frames": str(FRAMES)}
    return _tiny_sweep(tmp_path_factory.mktemp("sweep"), "ablation", data, ["full", "no_temporal"])


@pytest.fixture(scope="module")
def baseline_dir(tiny_synthetic: dict[str, str], swept: Path) -> Path:
    root = next(Path(tiny_synthetic["root"]).glob(f"kitti-*-3x{FRAMES}-*"))
    out = swept.parent / "baseline"
    assert dvo(["baseline", "--dataset", "kitti", "--root", str(root), "--sequences", "02", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def report(swept: Path, baseline_dir: Path) -> Path:
    return build_report([swept], swept.parent / "report", baseline_dir, "VISO-like", with_attention=True)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_every_table_is_written(report: Path) -> None:
    folder = report.parent
    kitti = _rows(folder / "kitti.csv")
    assert [r["Method"] for r in kitti] == ["mode=full", "mode=no_temporal", "VISO-like"]
    assert {"02 t_rel", "02 r_rel", "Avg t_rel", "Avg r_rel"} <= set(kitti[0])
    assert all(float(r["02 t_rel"]) > 0 for r in kitti[:2])  # the cells' drift (validation: `test: false`)
    ablation = _rows(folder / "sweep-ablation.csv")
    assert [r["mode="] for r in ablation] == ["full", "no_temporal"] and {"02", "Avg"} <= set(ablation[0])
    speed = _rows(folder / "speed.csv")  # the runs only: the baseline's scale is the ground truth's
    assert [r["Method"] for r in speed] == ["mode=full", "mode=no_temporal"]
    assert all(-1 <= float(r["02"]) <= 1 for r in speed)
    assert [r["Method"] for r in _rows(folder / "yaw.csv")] == ["mode=full", "mode=no_temporal"]
    text = report.read_text()
    assert "KITTI: t_rel" in text and "Sweep ablation" in text


@pytest.mark.slow
def test_every_plot_is_written(report: Path, swept: Path) -> None:
    folder = report.parent
    names = ["trajectory-02", "drift_vs_length", "drift_vs_speed"]
    names += [f"attention-mode={m}-{p}" for m in ("full", "no_temporal") for p in ("temporal", "channel", "salience")]
    for name in names:
        assert (folder / f"{name}.png").stat().st_size > 1000, name
        assert f"({name}.png)" in report.read_text()
    assert plots.plt.get_fignums() == []  # each figure closed once written
    # the cells had no predictions: the report made them from last.ckpt, one pose per frame
    assert len((swept.parent / "ablation-mode=full" / "predictions" / "02.txt").read_text().splitlines()) == FRAMES


def test_figures_draw_every_method_in_its_own_colour() -> None:
    """One figure per plot whatever the number of methods: each method a line of its own colour and label."""
    gt = np.cumsum(np.ones((20, 3)), axis=0)
    top = plots.top_view(gt, {"a": gt * 1.1, "b": gt * 0.9}, "xz")
    lines = top.axes[0].get_lines()
    assert [line.get_label() for line in lines] == ["Ground Truth", "a", "b", "Sequence Start"]
    assert np.allclose(lines[2].get_ydata(), gt[:, 2] * 0.9) and lines[1].get_color() != lines[2].get_color()
    tables = {label: [{"length": 100.0 * i, "t_rel": i * k, "r_rel": k} for i in (1, 2)] for label, k in
              (("a", 1.0), ("b", 2.0))}
    drift = plots.drift_vs_length(tables)
    for ax, key in zip(drift.axes, ("t_rel", "r_rel"), strict=True):
        assert [line.get_label() for line in ax.get_lines()] == ["a", "b"]
        assert list(ax.get_lines()[1].get_ydata()) == [row[key] for row in tables["b"]]
    for figure in (top, drift):
        plots.plt.close(figure)


@pytest.mark.slow
def test_baseline_lost_track_shows_x(baseline_dir: Path, swept: Path, tmp_path: Path) -> None:
    record = json.loads((baseline_dir / "02.json").read_text())
    lost = tmp_path / "lost"
    lost.mkdir()
    (lost / "02.json").write_text(json.dumps({**record, "lost_track": True}))
    build_report([swept], tmp_path / "report", lost, "lost")
    row = _rows(tmp_path / "report" / "kitti.csv")[-1]
    assert row["02 t_rel"] == LOST and row["Avg t_rel"] == LOST


@pytest.mark.slow
def test_stretches_score_every_method_where_the_baseline_lost_track(baseline_dir: Path, swept: Path,
                                                                     tmp_path: Path) -> None:
    record = json.loads((baseline_dir / "02.json").read_text())
    unmeasured = [3 <= i <= 9 for i in range(len(record["status"]))]  # one stretch of 7 frames
    lost = tmp_path / "lost"
    lost.mkdir()
    (lost / "02.json").write_text(json.dumps({**record, "unmeasured": unmeasured}))
    shutil.copy(baseline_dir / "02.txt", lost / "02.txt")
    build_report([swept], tmp_path / "report", lost, "VISO-like")
    summary = {r["method"]: r for r in _rows(tmp_path / "report" / "stretches.csv")}
    assert set(summary) == {"mode=full", "mode=no_temporal", "VISO-like"}
    assert all(r["stretches"] == "1" and float(r["trans_pct mean"]) >= 0 for r in summary.values())
    assert summary["mode=full"]["better than baseline"] in ("0/1", "1/1")
    (row, *_) = _rows(tmp_path / "report" / "stretch-errors.csv")
    assert row["frames"] == "3-9" and float(row["path_m"]) > 0


def test_stretch_error_by_hand() -> None:
    from dvo.core.stretches import runs, stretch_error, stretches

    assert runs(np.array([1, 1, 0, 1, 0, 0, 1], bool)) == [(0, 1), (3, 3), (6, 6)]
    assert stretches(np.array([0, 1, 1, 1, 0, 1, 1], bool), 2) == [(1, 3), (5, 6)]
    gt = np.repeat(np.eye(4)[None], 5, 0)
    gt[:, 2, 3] = np.arange(5.0)  # 1 m per frame along z
    est = gt.copy()
    est[2:, 2, 3] = est[2:, 2, 3] - 0.5  # the step into frame 2 is half as long
    error = stretch_error(est, gt, 2, 3)  # from frame 1 to frame 3: 2 m true, 1.5 m estimated
    assert error["path_m"] == pytest.approx(2.0) and error["trans_pct"] == pytest.approx(25.0)
    assert error["rot_deg"] == pytest.approx(0.0)


def test_average_is_the_mean_of_tracked_sequences() -> None:
    method = Method("m", {"t_rel/00": 1.0, "t_rel/01": 3.0, "t_rel/02": 100.0}, None, Path("."), lost={"02"})
    assert average(method, "t_rel", ["00", "01", "02"]) == 2.0


def test_inputs_must_be_runs_or_sweeps(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="neither a run directory"):
        collect([tmp_path])


def test_seed_tables_average_the_cells_over_seeds() -> None:
    def cell(mode: str, seed: str, t_rel: float) -> Method:
        return Method(f"{mode}-seed{seed}", {"t_rel/20": t_rel, "t_rel/21": t_rel + 2}, None, Path("."),
                      sweep="ablation", grid={"": mode, "seed": seed})

    methods = [cell("tracking", "0", 50.0), cell("tracking", "1", 54.0), cell("full", "0", 40.0)]
    (table,) = seed_tables(methods)
    assert table.name == "seeds-ablation"
    tracking, full = table.rows
    assert tracking[""] == "tracking" and tracking["seeds"] == 2
    assert tracking["t_rel mean"] == pytest.approx(53.0)  # Avg rows 51 and 55
    assert tracking["t_rel std"] == pytest.approx(2 * math.sqrt(2))
    assert full["seeds"] == 1 and full["t_rel mean"] == pytest.approx(41.0) and full["t_rel std"] == "-"
    assert "r_rel mean" not in tracking  # no such metric in the cells
    assert full["paired t_rel mean"] == pytest.approx(-10.0) and full["paired t_rel std"] == "-"  # seed 0 only
    assert "paired t_rel mean" not in tracking  # the reference group
    assert seed_tables([Method("run", {}, None, Path("."), sweep="ablation", grid={"": "full"})]) == []


@pytest.mark.slow
def test_runs_on_kitti_and_tum_layouts_in_one_report(tiny_synthetic: dict[str, str], swept: Path,
                                                     tmp_path: Path) -> None:
    tum_data = {**tiny_synthetic, "layout": "tum", "motion": "handheld", "frames": "60"}
    tum = _tiny_sweep(tmp_path, "tum", tum_data, ["full"], ("--monitor", "val/rpe_trans"))
    folder = build_report([swept, tum], tmp_path / "report").parent
    kitti_rows, tum_rows = _rows(folder / "kitti.csv"), _rows(folder / "tum.csv")
    assert [r["Method"] for r in kitti_rows] == ["ablation/mode=full", "mode=no_temporal"]  # rows of its data only
    assert [r["Method"] for r in tum_rows] == ["tum/mode=full"]
    assert float(tum_rows[0]["rgbd_dataset_synth_02"]) > 0  # each run is predicted on its own test split
    speed = _rows(folder / "speed.csv")
    assert speed[0]["rgbd_dataset_synth_02"] == "-" and speed[2]["02"] == "-"
    assert -1 <= float(speed[2]["rgbd_dataset_synth_02"]) <= 1
    assert (folder / "trajectory-rgbd_dataset_synth_02.png").is_file() and (folder / "trajectory-02.png").is_file()
    predicted = tum.parent / "tum-mode=full" / "predictions" / "rgbd_dataset_synth_02.txt"
    assert len([line for line in predicted.read_text().splitlines() if not line.startswith("#")]) == 60


def test_seed_tables_leave_out_cells_that_did_not_learn() -> None:
    def cell(seed: str, t_rel: float, speed: float) -> Method:
        values = {"t_rel/20": t_rel, "speed_corr/20": speed, "memory_occupancy": 0.5, "attention_entropy": 1.0}
        return Method(f"full-seed{seed}", values, None, Path("."), sweep="ablation", grid={"": "full", "seed": seed})

    (table,) = seed_tables([cell("0", 10.0, 0.9), cell("1", 12.0, 0.85), cell("2", 60.0, 0.1)])
    (row,) = table.rows
    assert row["learned"] == "2/3" and row["seeds"] == 3
    assert row["t_rel mean"] == pytest.approx(11.0) and row["speed_corr mean"] == pytest.approx(0.875)
    assert row["memory_occupancy mean"] == pytest.approx(0.5) and row["attention_entropy std"] == 0.0
    (none,) = seed_tables([cell("0", 50.0, 0.1), cell("1", 70.0, 0.2)])[0].rows
    assert none["learned"] == "0/2" and none["t_rel mean"] == pytest.approx(60.0)  # all cells, marked 0/2


def test_tables_take_the_columns_of_every_row(tmp_path: Path) -> None:
    from dvo.report import Table

    table = Table("t", "T", [{"a": 1.0}, {"a": 2.0, "b": 3.0}])
    assert table.columns == ["a", "b"] and "| 1.000 | - |" in table.markdown()
    assert table.write_csv(tmp_path).read_text().splitlines() == ["a,b", "1.0,-", "2.0,3.0"]


def test_a_test_run_of_another_checkpoint_predicts_from_it(swept: Path, tmp_path: Path) -> None:
    from dvo.lit.run import RunDir
    from dvo.report import checkpoint_of

    cell = RunDir(swept.parent / "ablation-mode=full")
    assert checkpoint_of(cell) == cell.last_checkpoint
    tested = tmp_path / "tested"
    tested.mkdir()
    (tested / "config.yaml").write_text(f"ckpt_path: {cell.last_checkpoint}\n")
    assert checkpoint_of(RunDir(tested)) == cell.last_checkpoint
    (tested / "config.yaml").write_text("ckpt_path: null\n")
    with pytest.raises(DataError, match="no weights to predict from"):
        checkpoint_of(RunDir(tested))


def test_a_metric_without_a_value_is_a_dash(tmp_path: Path) -> None:
    """A validation sequence shorter than KITTI's 100 m segments has t_rel null in results.json (issue 35)."""
    run = tmp_path / "short"
    run.mkdir()
    values = {"val/t_rel/01": None, "val/r_rel/01": None, "val/ate/01": 0.5}
    (run / "results.json").write_text(json.dumps({"fit": {"status": "finished", "val": values}}))
    table = kitti_table(collect([run]))
    assert table is not None
    assert table.rows == [{"Method": "short", "01 t_rel": "-", "01 r_rel": "-", "Avg t_rel": "-", "Avg r_rel": "-"}]
    assert "| short | - | - | - | - |" in table.markdown()
