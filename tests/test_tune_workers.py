"""`dvo tune` workers sharing one study in a real PostgreSQL server (the `postgres_url` fixture): two workers
reach the requested trial count, one killed mid-trial, its trial retried, no trial lost or duplicated."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from tests.conftest import tiny_run_file

pytestmark = pytest.mark.slow


def _worker(search: Path, url: str, runs: Path) -> subprocess.Popen:
    """`dvo tune` of 3 trials, in its own process group (killed with it, as SLURM kills a job)."""
    command = [sys.executable, "-m", "dvo.cli", "tune", str(search), "--trials", "3", "--storage", url,
               "--runs-dir", str(runs), "--heartbeat", "1"]
    return subprocess.Popen(command, env={**os.environ, "WANDB_MODE": "disabled"}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def _running_trial_of(study: optuna.Study, worker: subprocess.Popen, runs: Path) -> optuna.trial.FrozenTrial | None:
    """The trial `worker` runs, once its `dvo fit` has started, else None."""
    for trial in study.get_trials(states=(TrialState.RUNNING,)):
        if trial.user_attrs.get("worker", "").endswith(f":{worker.pid}") and (
                runs / trial.user_attrs["run"] / "launch.log").is_file():
            return trial
    return None


def test_two_workers_one_killed_mid_trial(postgres_url, tiny_fit_args, tmp_path):
    search = tiny_run_file(tmp_path / "search.yaml", tiny_fit_args, """name: workers
metric: val/ate
space:
  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}
""")
    runs = tmp_path / "tune-runs"
    doomed, survivor = _worker(search, postgres_url, runs), _worker(search, postgres_url, runs)
    try:
        deadline = time.monotonic() + 300
        while True:
            assert doomed.poll() is None and time.monotonic() < deadline, "the first worker started no trial"
            try:
                study = optuna.load_study(study_name="workers", storage=postgres_url)
            except KeyError:  # not created yet
                time.sleep(0.5)
                continue
            if killed := _running_trial_of(study, doomed, runs):
                break
            time.sleep(0.5)
        time.sleep(1)  # into its fit
        os.killpg(doomed.pid, signal.SIGKILL)  # the worker and its trial's `dvo fit`
        doomed.wait()
        out, _ = survivor.communicate(timeout=600)
    finally:
        for proc in (doomed, survivor):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    assert survivor.returncode == 0, out[-3000:]
    trials = optuna.load_study(study_name="workers", storage=postgres_url).get_trials()
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    assert len(complete) == 3
    complete_runs = sorted(t.user_attrs["run"] for t in complete)
    assert len(set(complete_runs)) == 3  # no run completed twice
    assert [t.number for t in trials if t.state == TrialState.FAIL] == [killed.number]
    (retry,) = [t for t in complete if t.user_attrs.get("retry_of") == killed.number]
    assert retry.user_attrs["run"] == killed.user_attrs["run"] and retry.params == killed.params
    assert sorted(p.name for p in runs.iterdir() if p.name.startswith("workers-t")) == complete_runs  # none lost
    for run in complete_runs:
        assert json.loads((runs / run / "results.json").read_text())["fit"]["status"] == "finished"
