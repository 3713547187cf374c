"""One process per run directory (`dvo.lit.lock`): a second `dvo fit` on a run another process holds stops
before writing anything and names the holder; a sweep leaves such a cell to its holder and runs the others;
the lock goes with its process, however it ends."""

import errno
import fcntl
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from dvo import runner
from dvo.cli import main
from dvo.errors import RunInUseError
from dvo.lit.lock import launches_run, run_lock
from dvo.runner import RunSpec
from tests.conftest import tiny_run_file

HOLD = "from pathlib import Path; import sys, time; from dvo.lit.lock import run_lock\n" \
       "with run_lock(Path(sys.argv[1]), 'fit'):\n    print('held', flush=True); time.sleep(120)\n"


@pytest.fixture
def holder():
    """`holder(root)`: another process that holds run directory `root` until the test ends (or kills it)."""
    procs = []

    def hold(root: Path) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, "-c", HOLD, str(root)], stdout=subprocess.PIPE, text=True)
        procs.append(proc)
        assert proc.stdout.readline().strip() == "held"
        return proc

    yield hold
    for proc in procs:
        proc.kill()
        proc.wait()


def test_a_file_system_without_locks_runs_with_a_warning(monkeypatch, tmp_path) -> None:
    def no_locks(fd: int, operation: int) -> None:
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    with pytest.warns(UserWarning, match=r"run/lock: the file system does not lock files \(No locks available\)"), \
            run_lock(tmp_path / "run", "fit"):
        pass


def test_a_held_run_names_its_holder_and_is_free_once_the_holder_is_killed(holder, tmp_path) -> None:
    proc = holder(tmp_path / "run")
    with pytest.raises(RunInUseError, match=rf"run: the run is in use by pid {proc.pid} on .*`dvo fit`"), \
            run_lock(tmp_path / "run", "test"):
        pass
    proc.send_signal(signal.SIGKILL)  # no clean-up: the kernel releases the lock
    proc.wait()
    with run_lock(tmp_path / "run", "test"):
        assert json.loads((tmp_path / "run" / "lock").read_text())["command"] == "test"


def test_dvo_fit_on_a_run_in_use_exits_75_and_writes_nothing(holder, tiny_fit_args, tmp_path, capsys) -> None:
    run = tmp_path / "runs" / "busy"
    proc = holder(run)
    assert main(["fit", *tiny_fit_args, "--name", "busy"]) == RunInUseError.status == 75
    err = capsys.readouterr().err
    assert f"runs/busy: the run is in use by pid {proc.pid}" in err
    assert sorted(p.name for p in run.iterdir()) == ["lock"]  # no config.yaml, checkpoints, logs


def test_a_sweep_leaves_a_cell_in_use_to_its_holder_and_runs_the_others(holder, tiny_fit_args, tmp_path,
                                                                        capsys) -> None:
    body = "name: grid\ngrid:\n  seed_everything: [0, 1]\nlabels:\n  seed_everything: seed\ntest: false\n"
    grid = tiny_run_file(tmp_path / "grid.yaml", tiny_fit_args, body)
    runs = tmp_path / "runs"
    holder(runs / "grid-seed0")
    assert main(["sweep", str(grid), "--runs-dir", str(runs)]) == 0
    out = capsys.readouterr().out
    assert "skipped: grid-seed0 (another process runs it)" in out and "done: grid-seed1" in out
    assert "1 cells run in another process, left to it: grid-seed0" in out
    summary = (runs / "grid" / "summary.csv").read_text().splitlines()
    assert [line.split(",")[1:3] for line in summary[1:]] == [["grid-seed0", "running elsewhere"],
                                                               ["grid-seed1", "finished"]]
    assert json.loads((runs / "grid-seed1" / "results.json").read_text())["fit"]["status"] == "finished"
    assert not (runs / "grid-seed0" / "results.json").exists()


def test_a_cell_another_process_finished_meanwhile_is_not_run_again(monkeypatch, tmp_path) -> None:
    """Two launches of one sweep each list the unfinished cells when they start; by the time one reaches a
    cell, the other may have trained and tested it: neither step runs again (a test only after its fit)."""
    launched = []
    monkeypatch.setattr(runner, "_call", lambda command, out: launched.append(command[3]) or 0)
    spec = RunSpec(name="cell", configs=[], runs_dir=str(tmp_path))
    spec.run.root.mkdir()
    spec.run.results.write_text(json.dumps({"fit": {"status": "finished"}}))
    runner.execute(spec)
    assert launched == ["test"]
    spec.run.results.write_text(json.dumps({"fit": {"status": "finished"}, "test": {"test/rpe_trans": 0.3}}))
    runner.execute(spec)
    assert launched == ["test"]


@pytest.mark.parametrize(("variable", "value", "holds"), [
    (None, None, True), ("RANK", "0", True), ("LOCAL_RANK", "1", False), ("RANK", "3", False),
    ("NODE_RANK", "1", False), ("SLURM_PROCID", "2", False),
])
def test_only_the_launching_rank_holds_the_run(variable, value, holds, monkeypatch) -> None:
    """Lightning's DDP launcher starts ranks 1.. with the same command (LOCAL_RANK set), torchrun and srun
    give every rank its number: only rank 0 of node 0 takes the lock, or the ranks would lock each other out."""
    for name in ("RANK", "LOCAL_RANK", "NODE_RANK", "GROUP_RANK", "SLURM_PROCID"):
        monkeypatch.delenv(name, raising=False)
    if variable:
        monkeypatch.setenv(variable, value)
    assert launches_run() is holds
