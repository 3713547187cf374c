"""The platform in real processes: SIGKILL and relaunch, 2-process DDP with gloo, sweeps, Optuna."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from dvo.cli import main
from tests.conftest import GRID_2X2, tiny_run_file

pytestmark = pytest.mark.slow


def _dvo(args: list[str], prefix: tuple[str, ...] | list[str] = (), **kwargs) -> subprocess.CompletedProcess:
    """`dvo <args>` in a subprocess (after `prefix`, a launcher such as srun)."""
    env = {**os.environ, "WANDB_MODE": "disabled"}
    return subprocess.run([*prefix, sys.executable, "-m", "dvo.cli", *args], env=env, capture_output=True, text=True,
                          **kwargs)


def _runs(args: list[str]) -> Path:
    return Path(args[args.index("--runs_dir") + 1])


def _step(ckpt: Path) -> int:
    return torch.load(ckpt, map_location="cpu", weights_only=False)["global_step"]


def test_sigkill_then_the_same_command_resumes(tiny_fit_args):
    args = ["fit", *tiny_fit_args, "--name", "killed", "--trainer.max_steps", "200",
            "--trainer.val_check_interval", "1000", "--save_every_n_steps", "2"]
    last = _runs(tiny_fit_args) / "killed" / "checkpoints" / "last.ckpt"
    env = {**os.environ, "WANDB_MODE": "disabled"}
    proc = subprocess.Popen([sys.executable, "-m", "dvo.cli", *args], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not (last.is_file() and _step(last) >= 4):
        assert proc.poll() is None and time.monotonic() < deadline, "training did not reach step 4"
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = _step(last)
    assert 4 <= killed_at < 200
    args[args.index("200")] = str(killed_at + 4)  # the same command, with a nearer end to keep the test short
    done = _dvo(args, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"resuming killed from {last}" in done.stderr
    assert _step(last) == killed_at + 4


def _killed_when(args: list[str], appears: Path) -> None:
    """`dvo <args>` in a subprocess, killed with SIGKILL once `appears` exists (unless it ended before)."""
    env = {**os.environ, "WANDB_MODE": "disabled"}
    proc = subprocess.Popen([sys.executable, "-m", "dvo.cli", *args], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not appears.exists() and proc.poll() is None:
        assert time.monotonic() < deadline, f"{appears} did not appear"
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert appears.exists(), f"dvo {args[0]} ended (exit status {proc.returncode}) before it wrote"


def _whole(path: Path) -> None:
    """Asserts that an output file of `dvo predict-seq` or `dvo export` is complete: it reads back."""
    if path.suffix == ".txt":
        assert np.loadtxt(path).shape == (160, 12), path  # a trajectory of the tiny set's 160 frames
    elif path.suffix == ".json":
        assert json.loads(path.read_text())["frames"] == 160, path
    else:
        torch.export.load(path)


@pytest.mark.parametrize("command", ["predict-seq", "export"])
def test_sigkill_during_export_or_predict_seq_then_a_rerun_leaves_whole_files(command, tiny_run, tiny_synthetic,
                                                                                tmp_path):
    """Killed as soon as its output folder appears (at its first write), a command leaves whole files or none;
    run again, it writes every file, whole, and no temporary file of the killed one is left."""
    out = tmp_path / "out"
    if command == "predict-seq":
        root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))
        args = ["predict-seq", "--ckpt", str(tiny_run / "checkpoints" / "last.ckpt"), "--dataset", "kitti",
                "--root", str(root), "--sequences", "00", "01", "02", "--out", str(out), "--device", "cpu"]
        files = [f"{name}{suffix}" for name in ("00", "01", "02") for suffix in (".json", ".txt")]
    else:
        args = ["export", "--ckpt", str(tiny_run), "--format", "torch-export", "--out", str(out / "vo.pt2")]
        files = ["vo.pt2"]
    _killed_when(args, out)
    left = [path for path in out.iterdir() if not path.name.startswith(".")]  # not the killed writer's temporary
    for path in left:
        _whole(path)
    assert command == "export" or len(left) < len(files)  # killed partway (a program is one write)
    done = _dvo(args, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert sorted(p.name for p in out.iterdir()) == files
    for name in files:
        _whole(out / name)


@pytest.mark.parametrize("launcher", ["local", "srun"])
def test_ddp_two_processes_metric_equals_single_process(tiny_fit_args, launcher, request):
    """A 2-process DDP fit (gloo), its processes started by Lightning or as 2 tasks of `srun` on the SLURM test
    cluster (ranks from SLURM): its validation metrics, computed with the sequences split over the ranks and
    gathered, equal a single-process validation of the same checkpoint."""
    srun = []
    if launcher == "srun":
        request.getfixturevalue("slurm_cluster")
        srun = ["srun", "--nodes=1", "--ntasks-per-node=2", "--cpus-per-task=1", "--job-name=dvo-ddp"]
    ddp = ["--data.init_args.val_count", "2", "--trainer.max_steps", "4", "--trainer.val_check_interval", "4"]
    fit = _dvo(["fit", *tiny_fit_args, *ddp, "--name", "ddp", "--trainer.strategy", "ddp",
                "--trainer.devices", "2"], timeout=300, prefix=srun)
    assert fit.returncode == 0, fit.stderr[-3000:]
    run = _runs(tiny_fit_args) / "ddp"
    results = json.loads((run / "results.json").read_text())
    assert results["fit"]["global_step"] == 4
    ddp_val = results["fit"]["val"]
    assert main(["validate", *tiny_fit_args, *ddp, "--name", "single", "--ckpt_path",
                 str(run / "checkpoints" / "last.ckpt")]) == 0
    single_val = json.loads((_runs(tiny_fit_args) / "single" / "results.json").read_text())["validate"]
    assert len([k for k in single_val if k.startswith("val/t_rel/")]) == 2  # both sequences seen
    assert ddp_val.keys() == single_val.keys()
    assert all(math.isfinite(single_val[k]) for k in ("val/t_rel", "val/r_rel", "val/ate"))
    for key in single_val:  # null: not measurable (a metric without data, written as JSON null)
        if single_val[key] is None:
            assert ddp_val[key] is None, key
        else:
            assert ddp_val[key] == pytest.approx(single_val[key], rel=1e-5), key


def test_ddp_precise_batchnorm_averages_each_ranks_statistics(tiny_fit_args, monkeypatch):
    """`--precise_bn_batches` under 2-process DDP: the final statistics are the mean over the ranks of each rank's
    recalibration on its own shard of the training windows, recomputed here one rank at a time."""
    import lightning as L

    import dvo.data.resumable
    from dvo.inference import instantiate, load_module, run_config, without_initial_weights
    from dvo.lit.precise_bn import recalibrate

    ddp = ["--data.init_args.val_count", "2", "--trainer.max_steps", "2", "--trainer.val_check_interval", "2",
           "--precise_bn_batches", "2",
           "--model.init_args.network.init_args.batch_norm", "true"]
    fit = _dvo(["fit", *tiny_fit_args, *ddp, "--name", "ddp_bn", "--trainer.strategy", "ddp", "--trainer.devices",
                "2"], timeout=300)
    assert fit.returncode == 0, fit.stderr[-3000:]
    ckpt = _runs(tiny_fit_args) / "ddp_bn" / "checkpoints" / "last.ckpt"
    saved = torch.load(ckpt, map_location="cpu", weights_only=True)["state_dict"]
    data = instantiate(without_initial_weights(run_config(ckpt)), "data", L.LightningDataModule)
    per_rank = []
    torch.manual_seed(0)  # conf/demo.yaml's seed_everything, which orders the training windows
    for rank in (0, 1):
        monkeypatch.setattr(dvo.data.resumable, "_rank_world", lambda rank=rank: (rank, 2))
        module = load_module(ckpt)
        recalibrate(module, data.train_dataloader(), 2, seed=0)
        per_rank.append(module.state_dict())
    stats = [k for k in saved if k.endswith(("running_mean", "running_var"))]
    assert stats and not torch.allclose(per_rank[0][stats[0]], per_rank[1][stats[0]])  # the shards differ
    for key in stats:
        torch.testing.assert_close(saved[key], (per_rank[0][key] + per_rank[1][key]) / 2, msg=key)


def test_sweep_completes_is_interrupted_and_resumes(tiny_fit_args, tmp_path):
    sweep = tiny_run_file(tmp_path / "grid.yaml", tiny_fit_args, GRID_2X2)
    runs = tmp_path / "sweep-runs"
    env = {**os.environ, "WANDB_MODE": "disabled"}
    proc = subprocess.Popen([sys.executable, "-m", "dvo.cli", "sweep", str(sweep), "--runs-dir", str(runs)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    first = runs / "grid-T4-tracking" / "results.json"
    deadline = time.monotonic() + 300
    while not (first.is_file() and json.loads(first.read_text()).get("fit", {}).get("status") == "finished"):
        assert proc.poll() is None and time.monotonic() < deadline, "first cell did not finish"
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and the cell it is running
    proc.wait()
    done = _dvo(["sweep", str(sweep), "--runs-dir", str(runs), "--jobs", "2"], timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "4 cells, 1 finished" in done.stdout or "4 cells, 2 finished" in done.stdout
    summary = (runs / "grid" / "summary.csv").read_text().splitlines()
    assert len(summary) == 5 and all(",finished," in row for row in summary[1:])
    md = (runs / "grid" / "summary.md").read_text()
    for cell in ("grid-T4-tracking", "grid-T4-full", "grid-T5-tracking", "grid-T5-full"):
        assert cell in md


def test_optuna_study_of_two_trials_resumes_to_three(tiny_fit_args, tmp_path):
    search = tiny_run_file(tmp_path / "search.yaml", tiny_fit_args, """name: study
metric: val/ate
space:
  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}
""")
    runs = tmp_path / "tune-runs"
    first = _dvo(["tune", str(search), "--trials", "2", "--runs-dir", str(runs)], timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "0 trials complete, running 2 more" in first.stdout
    again = _dvo(["tune", str(search), "--trials", "3", "--runs-dir", str(runs)], timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "2 trials complete, running 1 more" in again.stdout
    import optuna

    study = optuna.load_study(study_name="study", storage=f"sqlite:///{runs / 'study' / 'study.db'}")
    assert len([t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]) == 3
    assert sorted(p.name for p in runs.iterdir() if p.name.startswith("study-t")) == [
        "study-t0", "study-t1", "study-t2"]
