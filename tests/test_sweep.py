"""`dvo sweep` and `dvo tune` without training: the CPU threads each parallel cell gets, one-line errors for
malformed sweep and search files, mistyped options and bad study storages (before anything runs), retried,
failed and surplus trials."""

import os
import re
import signal
import sys
import threading
import time
from pathlib import Path

import optuna
import pytest
import yaml

from dvo import sweep, tune
from dvo.cli import main
from dvo.cli import sweep as sweep_command
from dvo.runner import RunSpec


def _grid(tmp_path: Path) -> Path:
    path = tmp_path / "grid.yaml"
    spec = {"name": "grid", "configs": ["conf/demo.yaml"], "grid": {"seed_everything": [0, 1]}}
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.fixture
def launched(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str | None]]:
    """Cells 'run' by recording their name and the OMP_NUM_THREADS they would inherit."""
    seen = []
    monkeypatch.setattr(sweep_command, "is_finished", lambda spec: False)
    monkeypatch.setattr(sweep_command, "execute",
                        lambda spec: seen.append((spec.name, os.environ.get("OMP_NUM_THREADS"))))
    monkeypatch.setattr(os, "cpu_count", lambda: 4)  # dvo.runner.shared_cores divides them
    monkeypatch.setenv("OMP_NUM_THREADS", "restored after the test")
    return seen


def test_parallel_cells_share_the_cores(launched, monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("OMP_NUM_THREADS")
    assert main(["sweep", str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs"), "--jobs", "2"]) == 0
    assert sorted(launched) == [("grid-seed_everything0", "2"), ("grid-seed_everything1", "2")]


def test_threads_the_user_set_are_kept(launched, tmp_path) -> None:
    os.environ["OMP_NUM_THREADS"] = "3"
    main(["sweep", str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs"), "--jobs", "2"])
    assert {threads for _, threads in launched} == {"3"}


def test_one_job_leaves_the_threads_alone(launched, monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("OMP_NUM_THREADS")
    main(["sweep", str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs")])
    assert {threads for _, threads in launched} == {None}


def test_a_sigterm_stops_the_running_cell_and_starts_no_other(monkeypatch, tmp_path, capsys) -> None:
    """SIGTERM to a sweep (`kill`, a preemption) goes on to the running cell's process, and the cells still
    queued are not started: the sweep waits, says which, and exits with an error; rerunning resumes them."""
    started = tmp_path / "started"
    sleeper = [sys.executable, "-c", f"open({str(started)!r}, 'a').write('x'); import time; time.sleep(60)"]
    monkeypatch.setattr(sweep_command, "is_finished", lambda spec: False)
    monkeypatch.setattr(sweep_command, "check_options", lambda specs, source: None)
    monkeypatch.setattr(RunSpec, "command", lambda self, sub: sleeper)

    def stop_once_started() -> None:
        while not started.exists():
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=stop_once_started, daemon=True).start()
    spec = {"name": "grid", "configs": ["conf/demo.yaml"], "grid": {"seed_everything": [0, 1, 2]}}
    (tmp_path / "grid.yaml").write_text(yaml.safe_dump(spec))
    began = time.monotonic()
    code, err = _dvo(["sweep", str(tmp_path / "grid.yaml"), "--runs-dir", str(tmp_path / "runs")], capsys)
    assert code != 0 and time.monotonic() - began < 30  # the sleeper got the SIGTERM
    assert started.read_text() == "x"  # one process started, none after the signal
    assert "grid-seed_everything0: `dvo fit` exited with status -15" in err
    for cell in (1, 2):
        assert f"grid-seed_everything{cell}: `dvo fit` not started, stopped by SIGTERM" in err
        log = tmp_path / "runs" / f"grid-seed_everything{cell}" / "launch.log"
        assert "not started: stopped by SIGTERM" in log.read_text()


def _dvo(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """`dvo ARGV` through the real entry point: (exit status, stderr)."""
    code = main(argv)
    return code, capsys.readouterr().err


def _file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "study.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["sweep", "tune"])
@pytest.mark.parametrize(("text", "message"), [
    ("name: g\nconfigs: [conf/demo.yaml]\ngrid:\n  seed_everything: [0, 1\n  lr: 2\n",
     r"study\.yaml:5: invalid YAML at column 5: expected ',' or '\]', but got ':'"),
    ("- conf/demo.yaml\n- grid\n", r"study\.yaml: the top level must be a mapping of keys, not a list$"),
    ("just words\n", r"study\.yaml: the top level must be a mapping of keys, not a str$"),
    ("configs: conf/demo.yaml\n", r"study\.yaml: `configs` must be a list, not 'conf/demo\.yaml'$"),
])
def test_malformed_run_files_are_one_line_errors(command, text, message, tmp_path, capsys) -> None:
    code, err = _dvo([command, str(_file(tmp_path, text)), "--trials", "1", "--runs-dir", str(tmp_path / "runs")]
                     if command == "tune" else [command, str(_file(tmp_path, text)), "--runs-dir",
                                                str(tmp_path / "runs")], capsys)
    assert code == 2 and len(err.splitlines()) == 1 and "<unicode string>" not in err
    assert re.search(f"^dvo {command}: error: .*{message}", err.strip()), err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(("entry", "message"), [
    ("{type: float, low: 1.0e-5}", r"space\.model\.init_args\.lr: missing `high`"),
    ("{type: float, high: 1.0e-3}", r"space\.model\.init_args\.lr: missing `low`"),
    ("{type: float, low: 1.0e-3, high: 1.0e-5}", r"space\.model\.init_args\.lr: low 0\.001 is above high 1e-05"),
    ("{type: uniform, low: 0, high: 1}", r"space\.model\.init_args\.lr: type must be one of .* got 'uniform'"),
    ("{low: 0, high: 1}", r"space\.model\.init_args\.lr: type must be one of .* got None"),
    ("{type: float, low: 0, high: 1, step: 0.1}", r"space\.model\.init_args\.lr: unknown keys \['step'\]"),
    ("{type: float, low: 0, high: 1, log: true}", r"space\.model\.init_args\.lr: a log range needs low > 0"),
    ("{type: float, low: a, high: 1}", r"space\.model\.init_args\.lr: low and high must be numbers"),
    ("{type: int, low: 1.5, high: 4}", r"space\.model\.init_args\.lr: low and high must be integers"),
    ("{type: categorical, choices: []}", r"space\.model\.init_args\.lr: choices must be a non-empty list"),
    ("1.0e-4", r"space\.model\.init_args\.lr: must be a mapping with `type`"),
])
def test_bad_search_space_entries_name_the_key(entry, message, tmp_path, capsys) -> None:
    search = _file(tmp_path, f"configs: [conf/demo.yaml]\nspace:\n  model.init_args.lr: {entry}\n")
    code, err = _dvo(["tune", str(search), "--trials", "1", "--runs-dir", str(tmp_path / "runs")], capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert re.search(f"study\\.yaml: {message}", err), err
    assert not (tmp_path / "runs").exists()


def test_a_mistyped_sweep_option_fails_before_any_cell_runs(launched, tmp_path, capsys) -> None:
    grid = _grid(tmp_path)
    before = grid.read_bytes()
    code, err = _dvo(["sweep", str(grid), "--runs-dir", str(tmp_path / "runs"), "--", "--trainer.max_stepz", "3"],
                     capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert f"{grid}: run grid-seed_everything0: `dvo fit` refuses its options: unrecognized arguments: " \
           "--trainer.max_stepz 3" in err
    assert launched == [] and not (tmp_path / "runs").exists() and grid.read_bytes() == before


def test_a_mistyped_tune_option_fails_before_the_study_is_created(tmp_path, capsys) -> None:
    search = _file(tmp_path, "name: s\nconfigs: [conf/demo.yaml]\nspace:\n"
                             "  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}\n")
    code, err = _dvo(["tune", str(search), "--trials", "1", "--runs-dir", str(tmp_path / "runs"),
                      "--", "--model.init_args.lrr", "1"], capsys)
    assert code == 2 and "Parser key \"model\": dvo.lit.vo_module.VOModule: Option 'lrr' is not accepted" in err
    assert not (tmp_path / "runs").exists()


def _heartbeat_study(tmp_path: Path) -> optuna.Study:
    return tune.open_study(tune.Search("s", ["conf/demo.yaml"], {}), f"sqlite:///{tmp_path / 'study.db'}", 1)


def test_a_trial_whose_heartbeat_stops_fails_and_is_queued_again(tmp_path) -> None:
    study = _heartbeat_study(tmp_path)
    trial = study.ask()
    lr = trial.suggest_float("model.init_args.lr", 1e-5, 1e-3, log=True)
    trial.set_user_attr("run", "s-t0")
    study._storage.record_heartbeat(trial._trial_id)  # then its worker is killed: no more heartbeats
    tune._fail_stale(study)
    assert [t.state.name for t in study.get_trials(deepcopy=False)] == ["RUNNING"]  # within the grace period
    assert tune.counted_runs(study) == ["s-t0"]
    time.sleep(4.0)  # past twice the heartbeat, with margin for a loaded machine
    tune._fail_stale(study)
    assert [t.state.name for t in study.get_trials(deepcopy=False)] == ["FAIL", "WAITING"]
    assert tune.counted_runs(study) == ["s-t0"]  # the same run, not a new one
    retry = study.ask()  # the next trial takes the queued parameters and run
    assert retry.suggest_float("model.init_args.lr", 1e-5, 1e-3, log=True) == lr
    assert retry.user_attrs == {"retry_of": 0, "run": "s-t0"}


def test_failed_and_surplus_trials_do_not_count(tmp_path) -> None:
    study = _heartbeat_study(tmp_path)
    study.tell(study.ask(), 1.0)
    failed = study.ask()
    failed.set_user_attr("error", "ConfigError: run s-t1: `dvo fit` exited with status 1")
    study.tell(failed, state=optuna.trial.TrialState.FAIL)
    study.tell(study.ask(), state=optuna.trial.TrialState.PRUNED)
    running = study.ask()
    assert tune.counted_runs(study) == ["s-t0", "s-t3"]
    objective = tune.trial_objective(tune.Search("s", ["conf/demo.yaml"], {}), 2, [], str(tmp_path / "runs"))
    study.tell(running, 2.0)
    with pytest.raises(optuna.TrialPruned, match="the trials before s-t4 fill the 2 wanted"):
        objective(study.ask())


@pytest.mark.parametrize(("storage", "message"), [
    ("nonsense", r"--storage nonsense: not a database URL"),
    ("mysql://dvo:secret@db/dvo", r"--storage mysql://dvo:\*\*\*@db/dvo: its database driver MySQLdb is not installed"),
    ("sqlite:////no/such/folder/study.db", r"--storage sqlite:////no/such/folder/study\.db: cannot open the study "
                                           r"database: unable to open database file"),
    ("postgresql://u:secret@host:notaport/db", r"--storage postgresql://u:\*\*\*@host:notaport/db: not a database "
                                               r"URL: its port is not a number"),
    ("postgresql://u:sec@ret:pw@[::1/db", r"--storage postgresql://u:\*\*\*@\[::1/db: not a database URL: its port"),
])
def test_a_bad_storage_is_a_one_line_error(storage, message, tmp_path, capsys) -> None:
    """One line, the password masked (also in a URL that does not parse: sqlalchemy's own message holds it)."""
    search = _file(tmp_path, "name: s\nconfigs: [conf/demo.yaml]\nspace:\n"
                             "  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}\n")
    code, err = _dvo(["tune", str(search), "--trials", "1", "--storage", storage,
                      "--runs-dir", str(tmp_path / "runs")], capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert re.search(f"^dvo tune: error: {message}", err), err
    assert "secret" not in err and "ret:pw" not in err


def test_list_values_name_runs_without_brackets_or_spaces(tmp_path) -> None:
    path = tmp_path / "sizes.yaml"
    path.write_text(yaml.safe_dump({"name": "sizes", "configs": ["conf/demo.yaml"],
                                    "grid": {"data.init_args.image_size": [[128, 192], [64, 192]]},
                                    "labels": {"data.init_args.image_size": "size"}}))
    cells = sweep.Sweep.load(path).cells("runs", [])
    assert [spec.name for _, spec in cells] == ["sizes-size128x192", "sizes-size64x192"]
    assert cells[0][1].arguments("fit")[-2:] == ["--data.init_args.image_size", "[128, 192]"]


def test_a_key_without_a_label_prefixes_no_run_name_and_keeps_its_column(tmp_path) -> None:
    """`labels: {KEY: ""}` leaves the value alone in run names (`ablation-full-seed0`); the summary's column
    is still named, after the key's last part."""
    mode = "model.init_args.network.init_args.mode"
    grid = sweep.Sweep(name="ablation", configs=["conf/demo.yaml"],
                       grid={mode: ["tracking", "full"], "seed_everything": [0]},
                       labels={mode: "", "seed_everything": "seed"})
    cells = grid.cells(str(tmp_path), [])
    assert [spec.name for _, spec in cells] == ["ablation-tracking-seed0", "ablation-full-seed0"]
    rows = sweep.summary_rows(grid, cells)
    assert [(row["mode"], row["seed"], row["status"]) for row in rows] == [("tracking", 0, "incomplete"),
                                                                           ("full", 0, "incomplete")]


@pytest.mark.slow
def test_a_study_sweep_runs_and_resumes_from_the_study_folder(monkeypatch, tmp_path, capsys) -> None:
    """The study's stage-0 sweep, run from study/conf/sweeps at a tiny size: its cell trains and finishes; run
    again, the sweep finds it finished and launches nothing."""
    study = Path(__file__).parents[1] / "study" / "conf" / "sweeps" / "evidence_flow.yaml"
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    tiny = ["--trainer.max_steps", "2", "--trainer.val_check_interval", "2", "--wandb", "false",
            "--data.init_args.root", str(tmp_path / "data"), "--data.init_args.pairs", "16",
            "--data.init_args.image_size", "[32, 96]", "--model.init_args.network.init_args.width", "0.0625"]
    argv = ["sweep", str(study), "--runs-dir", str(tmp_path / "runs"), "--", *tiny]
    assert main(argv) == 0
    assert "1 cells, 0 finished, 1 to run" in capsys.readouterr().out
    run = tmp_path / "runs" / "evidence_flow-seed0"
    assert (run / "checkpoints" / "last.ckpt").is_file()

    def no_second_run(spec: RunSpec) -> None:
        raise AssertionError(f"{spec.name} ran again")

    monkeypatch.setattr(sweep_command, "execute", no_second_run)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "1 cells, 1 finished, 0 to run" in out and "evidence_flow-seed0" in out
