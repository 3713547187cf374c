"""The checkpoint a run starts from (`--ckpt_path`, or `last.ckpt` on resume): unreadable files, options that
differ from the checkpoint's and checkpoints with no steps left are one-line errors (exit 2), nothing written."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch

from dvo.cli import main
from tests.conftest import fit_args


def _dvo(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """`dvo ARGV` through the real entry point: (exit status, stderr)."""
    code = main(argv)
    return code, capsys.readouterr().err


def _files(folder: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def trained(tiny_synthetic: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> tuple[list[str], Path]:
    """The `dvo fit` options of a finished 6-step run, and its run directory (`trained`)."""
    args = fit_args(tiny_synthetic, tmp_path_factory.mktemp("runs"))
    assert main(["fit", *args, "--name", "trained"]) == 0
    return args, Path(args[args.index("--runs_dir") + 1]) / "trained"


def _broken_files(folder: Path) -> dict[str, tuple[Path, str]]:
    """Files that are not `dvo fit` checkpoints, each with what the error says of it."""
    whole = folder / "whole.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(64)}, "global_step": 3, "pytorch-lightning_version": "2"}, whole)
    files = {"empty": b"", "text": b"not a checkpoint\n", "truncated": whole.read_bytes()[:200]}
    for name, data in files.items():
        (folder / f"{name}.ckpt").write_bytes(data)
    torch.save({"w": torch.zeros(2)}, folder / "weights.pt")
    return {
        "empty": (folder / "empty.ckpt", "empty file (0 bytes)"),
        "text": (folder / "text.ckpt", "not a PyTorch file"),
        "truncated": (folder / "truncated.ckpt", "truncated (200 bytes; the end of its zip archive is missing)"),
        "tensors": (folder / "weights.pt", "no state_dict, global_step, pytorch-lightning_version"),
        "missing": (folder / "missing.ckpt", "checkpoint file not found"),
    }


@pytest.mark.parametrize("kind", ["empty", "text", "truncated", "tensors", "missing"])
@pytest.mark.parametrize("subcommand", ["fit", "test"])
def test_a_ckpt_path_that_is_not_a_checkpoint_is_a_one_line_error(tiny_fit_args, tmp_path, capsys, kind,
                                                                   subcommand):
    path, problem = _broken_files(tmp_path)[kind]
    before = path.read_bytes() if path.exists() else None
    code, err = _dvo([subcommand, *tiny_fit_args, "--name", "new", "--ckpt_path", str(path)], capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith(f"dvo {subcommand}: error: {path}: ") and problem in err
    assert kind == "missing" or "not a dvo checkpoint" in err
    assert (path.read_bytes() if path.exists() else None) == before
    assert not (tmp_path / "runs").exists()


def test_a_corrupt_last_checkpoint_is_kept_and_the_fallback_named(trained, tmp_path, capsys):
    args, source = trained
    runs = tmp_path / "runs"
    shutil.copytree(source, runs / "trained")
    last = runs / "trained" / "checkpoints" / "last.ckpt"
    last.write_bytes(last.read_bytes()[:1000])  # a copy cut short
    before = _files(runs)
    argv = ["fit", *args, "--runs_dir", str(runs), "--name", "trained", "--trainer.max_steps", "8"]
    code, err = _dvo(argv, capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert f"error: {last}: not a dvo checkpoint: truncated (1000 bytes;" in err
    assert "run trained cannot resume from it. It is left as it is: move it away (e.g. to last.ckpt.broken)" in err
    assert f"--ckpt_path {last.with_name('best.ckpt')}" in err
    assert _files(runs) == before


@pytest.mark.parametrize("subcommand", ["fit", "test"])
def test_model_options_that_differ_from_the_checkpoint_are_refused(trained, tmp_path, capsys, subcommand):
    args, run = trained
    argv = [subcommand, *args, "--runs_dir", str(tmp_path), "--name", "wider", "--ckpt_path",
            str(run / "checkpoints" / "last.ckpt"), "--trainer.max_steps", "8",
            "--model.init_args.network.init_args.width", "0.25", "--model.init_args.network.init_args.mode", "tracking"]
    code, err = _dvo(argv, capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert f"error: {run / 'checkpoints' / 'last.ckpt'}: the options differ from the checkpoint's: " in err
    assert "model.init_args.network.init_args.mode: 'tracking' given, 'full' in the checkpoint" in err
    assert "model.init_args.network.init_args.width: 0.25 given, 0.0625 in the checkpoint" in err
    assert not (tmp_path / "wider").exists()


def test_a_resume_with_other_data_options_is_refused(trained, tmp_path, capsys):
    args, source = trained
    shutil.copytree(source, tmp_path / "trained")
    before = _files(tmp_path)
    argv = ["fit", *args, "--runs_dir", str(tmp_path), "--name", "trained", "--trainer.max_steps", "8",
            "--data.init_args.seq_len", "4"]
    code, err = _dvo(argv, capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert "the options differ from the checkpoint's: data.init_args.seq_len: 4 given, 5 in the checkpoint" in err
    assert _files(tmp_path) == before


def test_a_checkpoint_with_no_steps_left_is_refused(trained, tmp_path, capsys):
    args, run = trained
    last = run / "checkpoints" / "last.ckpt"
    code, err = _dvo(["fit", *args, "--runs_dir", str(tmp_path), "--name", "more", "--ckpt_path", str(last)], capsys)
    assert code == 2
    assert err == (f"dvo fit: error: checkpoint {last} is at step 6 >= max_steps 6: nothing to train; "
                   "raise --trainer.max_steps\n")
    assert not (tmp_path / "more").exists()


def test_a_checkpoint_whose_options_agree_trains_on(trained, tmp_path):
    args, run = trained
    argv = ["fit", *args, "--runs_dir", str(tmp_path), "--name", "more", "--ckpt_path",
            str(run / "checkpoints" / "last.ckpt"), "--trainer.max_steps", "8"]
    assert main(argv) == 0
    results = json.loads((tmp_path / "more" / "results.json").read_text())["fit"]
    assert results["status"] == "finished" and results["global_step"] == 8


def test_a_relaunch_resumes_from_last_ckpt_not_a_newer_mid_step_hpc_checkpoint(tmp_path) -> None:
    """Lightning's hpc_ckpt_N.ckpt is written inside a signal handler, mid-step: last.ckpt (a step boundary)
    wins even when older; without it the newest hpc checkpoint is the fallback."""
    import os

    from dvo.lit.run import RunDir

    run = RunDir(tmp_path / "r")
    assert run.resume_checkpoint() is None
    run.checkpoints.mkdir(parents=True)
    for i, name in enumerate(["hpc_ckpt_1.ckpt", "hpc_ckpt_2.ckpt"]):
        (run.root / name).write_text("x")
        os.utime(run.root / name, (1000 + i, 1000 + i))
    assert run.resume_checkpoint() == run.root / "hpc_ckpt_2.ckpt"
    run.last_checkpoint.write_text("x")
    os.utime(run.last_checkpoint, (10, 10))  # older than both
    assert run.resume_checkpoint() == run.last_checkpoint
