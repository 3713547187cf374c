"""The `dvo` entry point in a real process: a standard output closed early (`dvo ... | head -1`)."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from dvo.cli import CLOSED_STDOUT_STATUS


def _tum_trajectory(path: Path, wobble: float) -> Path:
    """A 5 s TUM trajectory at 10 Hz along a gentle curve; `wobble` moves it sideways a little."""
    lines = []
    for i in range(50):
        t = i / 10
        yaw = 0.1 * t
        lines.append(f"{t:.2f} {t:.4f} {0.2 * math.sin(t) + wobble * math.sin(7 * t):.4f} 0 "
                     f"0 0 {math.sin(yaw / 2):.6f} {math.cos(yaw / 2):.6f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _with_stdout_closed(argv: list[str]) -> subprocess.CompletedProcess:
    """`dvo ARGV` whose reader closes stdout before the command writes anything."""
    env = {**os.environ, "WANDB_MODE": "disabled"}
    proc = subprocess.Popen([sys.executable, "-m", "dvo.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    proc.stdout.close()  # `| head -0`: the reader is gone before the first line
    err = proc.stderr.read()
    return subprocess.CompletedProcess(proc.args, proc.wait(timeout=120), None, err)


@pytest.mark.parametrize("command", ["help", "evaluate"])
def test_a_closed_stdout_exits_quietly_and_the_files_are_still_written(command, tmp_path):
    out = tmp_path / "metrics.json"
    argv = ["--help"] if command == "help" else [
        "evaluate", "--gt", str(_tum_trajectory(tmp_path / "gt.txt", 0.0)),
        "--est", str(_tum_trajectory(tmp_path / "est.txt", 0.01)), "--format", "tum", "--json", str(out)]
    done = _with_stdout_closed(argv)
    assert done.returncode == CLOSED_STDOUT_STATUS == 141
    assert done.stderr == ""  # no traceback, no "Exception ignored"
    if command == "evaluate":
        assert json.loads(out.read_text())["format"] == "tum"  # written although it comes after the tables


def test_the_architecture_page_lists_every_command():
    """docs/architecture.md's command table names each `dvo` subcommand with its module, and nothing else."""
    from dvo.cli import COMMANDS

    page = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    listed = dict(re.findall(r"^\| `dvo ([a-z-]+)(?: prepare)?` \| `([\w.]+)`", page, re.MULTILINE))
    assert listed == {name: module for name, (module, _) in COMMANDS.items()}
