"""On a real single-node SLURM cluster (the `slurm_cluster` fixture): a 2x2 sweep as an array job with one cell
requeued by its time-limit warning and one by `scontrol requeue`, all four finished and collected, the requeued
cells' weights equal to uninterrupted runs'; `scripts/slurm/train.sbatch` requeued by its warning signal."""

from __future__ import annotations

import contextlib
import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from dvo.cli import main
from dvo.sweep import Sweep
from tests.conftest import DEMO_CONFIG, GRID_2X2, tiny_run_file

pytestmark = pytest.mark.slow
ROOT = Path(__file__).parents[1]
# Long enough to be requeued mid-run, saved every 2 steps, validated once at the end.
STEPS = ["--trainer.max_steps", "30", "--trainer.val_check_interval", "30", "--save_every_n_steps", "2"]


def _step(ckpt: Path) -> int:
    return torch.load(ckpt, map_location="cpu", weights_only=False)["global_step"] if ckpt.is_file() else -1


def _weights(ckpt: Path) -> dict[str, torch.Tensor]:
    return torch.load(ckpt, map_location="cpu", weights_only=False)["state_dict"]


def _wait(what: str, until, timeout: float = 300) -> None:
    deadline = time.monotonic() + timeout
    while not until():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.5)


def _state(job: str) -> str:
    """The SLURM state of a job ("" once it has left the queue)."""
    return subprocess.run(["squeue", "-h", "-j", job, "-o", "%T"], capture_output=True, text=True).stdout.strip()


def _signal(command: list[str]) -> None:
    """Run a `scancel --signal` / `scontrol requeue` command once. `scancel` may answer "try again later" for a
    task of an array that still has pending tasks although it delivered the signal (more than once, even), so
    its status is not the test: what the task did is. (It retries for a while then: stopped after 5 s.)"""
    with contextlib.suppress(subprocess.TimeoutExpired):
        done = subprocess.run(command, capture_output=True, text=True, timeout=5)
        assert done.returncode == 0 or "try again later" in done.stderr, done.stderr


def _requeued(job: str, log: Path) -> None:
    """Wait until `job` is pending again, then let it start now (SLURM holds a requeued job for about 2 minutes,
    its credential lifetime; on a real cluster that wait is wanted)."""
    _wait(f"{job} pending after its requeue", lambda: _state(job) == "PENDING")
    subprocess.run(["scontrol", "update", f"JobId={job}", "StartTime=now"], check=True)
    assert log.exists()


def _same_weights(a: Path, b: Path) -> None:
    wa, wb = _weights(a), _weights(b)
    assert wa.keys() == wb.keys()
    for key in wa:
        torch.testing.assert_close(wa[key], wb[key], rtol=0, atol=0, msg=key)


def _uninterrupted(command: list[str], name: str, runs: Path) -> Path:
    """The same `dvo fit` command in one go under another name, one thread as a one-CPU task; its last.ckpt."""
    command = [*command]
    command[command.index("--name") + 1] = name
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "disabled"}
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return runs / name / "checkpoints" / "last.ckpt"


def test_sweep_array_job_requeued_cells_resume_and_collect(slurm_cluster, tiny_fit_args, tmp_path, capsys):
    body = GRID_2X2 + "slurm: {cpus-per-task: 1}\n"
    sweep_file = tiny_run_file(tmp_path / "grid.yaml", [*tiny_fit_args, *STEPS], body)
    runs = tmp_path / "slurm-runs"
    command = ["sweep", str(sweep_file), "--runs-dir", str(runs)]
    assert main([*command, "--collect"]) == 1  # nothing run yet
    assert main([*command, "--launcher", "slurm", "--slurm", "time=20"]) == 0
    out = capsys.readouterr().out
    job = out.split("array job ")[1].split()[0]
    script = (runs / "grid" / "slurm" / "sweep.sbatch").read_text()
    assert "#SBATCH --array=0,1,2,3" in script and "#SBATCH --time=20" in script and "--cpus-per-task=1" in script
    cells = Sweep.load(sweep_file).cells(str(runs), [])
    logs = [runs / "grid" / "slurm" / f"{job}_{i}.out" for i in range(4)]

    # Cell 0: the time-limit warning (SIGUSR1 to the batch process): the task requeues itself. Cell 1:
    # `scontrol requeue`, as a preemption. Both while they train (they run side by side, one CPU each).
    _wait("cells 0 and 1 at step 4", lambda: min(_step(cells[i][1].run.last_checkpoint) for i in (0, 1)) >= 4)
    _signal(["scontrol", "requeue", f"{job}_1"])
    _signal(["scancel", "--batch", "--signal=USR1", f"{job}_0"])
    for index in (0, 1):
        _requeued(f"{job}_{index}", logs[index])
    _wait("every task to end", lambda: _state(job) == "", timeout=600)

    assert main([*command, "--collect"]) == 0
    rows = list(csv.DictReader((runs / "grid" / "summary.csv").open()))
    assert [r["status"] for r in rows] == ["finished"] * 4 and all(float(r["t_rel"]) > 0 for r in rows)
    assert "requeueing job" in logs[0].read_text()
    for index in (0, 1):
        spec = cells[index][1]
        launch = (spec.run.root / "launch.log").read_text()
        assert "stopped by SIGTERM" in launch and f"resuming {spec.name}" in launch
        assert _step(spec.run.last_checkpoint) == 30
        _same_weights(spec.run.last_checkpoint, _uninterrupted(spec.command("fit"), f"straight-{index}", runs))
    assert main([*command, "--launcher", "slurm"]) == 0  # submitting again: nothing left to run
    assert "array job" not in capsys.readouterr().out


def test_train_sbatch_requeued_by_its_warning_signal_resumes_to_the_same_weights(slurm_cluster, tiny_fit_args,
                                                                                 tmp_path):
    """scripts/slurm/train.sbatch on one CPU task (the directives replaced on the sbatch line): SIGUSR1 to the
    task, Lightning's SLURM plugin requeues the job, the requeue's SIGTERM saves last.ckpt, the relaunch
    resumes; the final weights equal an uninterrupted run's."""
    args = [a for a in [*tiny_fit_args, *STEPS] if a not in ("--config", str(DEMO_CONFIG))]
    runs = tmp_path / "runs"
    log = tmp_path / "train.out"
    env = {**os.environ, "RUN_NAME": "requeued", "CONFIG": str(DEMO_CONFIG), "WANDB_MODE": "disabled",
           "OMP_NUM_THREADS": "1"}
    submitted = subprocess.run(
        ["sbatch", "--parsable", "--nodes=1", "--ntasks-per-node=1", "--gpus-per-node=0", "--cpus-per-task=1",
         "--mem=0", "--time=20", f"--output={log}", "scripts/slurm/train.sbatch", *args],
        cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    job = submitted.stdout.strip()
    last = runs / "requeued" / "checkpoints" / "last.ckpt"
    _wait("the job at step 4", lambda: _step(last) >= 4)
    _signal(["scancel", "--signal=USR1", job])  # as SLURM does 90 s before the time limit
    _requeued(job, log)
    _wait("the job to end", lambda: _state(job) == "", timeout=600)
    text = log.read_text()
    assert "stopped by SIGTERM" in text and "resuming requeued" in text, text[-3000:]
    assert _step(last) == 30
    command = [sys.executable, "-m", "dvo.cli", "fit", "--config", str(DEMO_CONFIG), "--name", "requeued",
               "--trainer.strategy", "ddp", "--trainer.devices", "1", *args]
    _same_weights(last, _uninterrupted(command, "straight", runs))
