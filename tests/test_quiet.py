"""A quiet console (dvo.quiet): `dvo fit`, `dvo test` and `dvo export` print dvo's own lines, Lightning's progress and
real warnings, not the libraries' notes; any other warning line fails the test. The runs log to wandb offline, as a
user's runs do by default."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dvo.quiet import unexpected_warnings
from tests.conftest import fit_args

# The warnings dvo means: an untrained network that does not read the motion (dvo.lit.sequence_metrics).
EXPECTED = ("the estimated per-frame speed is nearly constant", "the estimated yaw rate is nearly constant")


def _dvo(*args: str) -> str:
    """The console (stdout and stderr) of `dvo ARGS` in a process of its own, as a user sees it."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}
    done = subprocess.run([sys.executable, "-m", "dvo.cli", *args], capture_output=True, text=True, env=env,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout + done.stderr


@pytest.mark.slow
def test_fit_test_and_export_print_no_library_notes(tiny_synthetic, tmp_path: Path) -> None:
    args = [*fit_args(tiny_synthetic, tmp_path / "runs"), "--wandb", "true", "--name", "q", "--trainer.max_steps",
            "2", "--trainer.enable_model_summary", "true"]
    console = _dvo("fit", *args)
    console += _dvo("test", *args, "--ckpt_path", "last")
    last = tmp_path / "runs" / "q" / "checkpoints" / "last.ckpt"
    console += _dvo("test", *args[:-4], "--name", "other", "--ckpt_path", str(last))  # "dirpath has changed"
    console += _dvo("export", "--ckpt", str(tmp_path / "runs" / "q"), "--format", "torch-export",
                    "--out", str(tmp_path / "vo.pt2"))
    assert unexpected_warnings(console, EXPECTED) == []
    for note in ("litlogger", "dirpath has changed", "LeafSpec", "srun", "FLOPs", "model summary callbacks",
                 "anonymous setting", "Run history", "Run summary"):
        assert note not in console
    assert "Total params: " in console and "offline-run-" in console  # the model summary; where wandb's run is
