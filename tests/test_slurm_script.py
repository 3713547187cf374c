"""scripts/slurm/train.sbatch: requeue directives, and a `dvo fit` command line that parses."""

from __future__ import annotations

import os
import shlex
from pathlib import Path

import pytest
import yaml

from dvo.cli import main

ROOT = Path(__file__).parents[1]
SCRIPT = ROOT / "scripts" / "slurm" / "train.sbatch"
SLURM_VARIABLES = {"SLURM_NTASKS_PER_NODE": "4", "SLURM_NNODES": "2", "RUN_NAME": "kitti_paper-ddp",
                   "CONFIG": "conf/kitti_paper.yaml"}  # the script's default


def _directives() -> dict[str, str]:
    """`#SBATCH --key=value` lines as {key: value} ("" for flags)."""
    out = {}
    for line in SCRIPT.read_text().splitlines():
        if line.startswith("#SBATCH"):
            key, _, value = line.removeprefix("#SBATCH").strip().removeprefix("--").partition("=")
            out[key] = value
    return out


def _fit_arguments(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The arguments after `dvo fit` on the script's srun line, SLURM variables replaced by numbers."""
    for name, value in SLURM_VARIABLES.items():
        monkeypatch.setenv(name, value)
    command = SCRIPT.read_text().replace("\\\n", " ")
    (line,) = [line for line in command.splitlines() if line.startswith("srun ")]
    words = shlex.split(os.path.expandvars(line))
    assert words[:3] == ["srun", ".venv/bin/dvo", "fit"] and words[-1] == "$@"  # the script's arguments go to fit
    return words[3:-1]


def test_script_requests_requeue_and_the_warning_signal():
    directives = _directives()
    assert "requeue" in directives
    assert directives["signal"] == "SIGUSR1@90"
    assert directives["ntasks-per-node"] == directives["gpus-per-node"]  # one task per GPU, as Lightning wants
    assert {"nodes", "time", "job-name"} <= set(directives)


def test_fit_command_parses(monkeypatch, capsys):
    args = _fit_arguments(monkeypatch)
    assert args[args.index("--name") + 1] == "kitti_paper-ddp"  # fixed name: the requeued job finds last.ckpt
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit) as exit_info:
        main(["fit", *args, "--print_config"])
    assert exit_info.value.code in (0, None)
    config = yaml.safe_load(capsys.readouterr().out)
    trainer = config["trainer"]
    # devices: jsonargparse keeps "4" a string (Lightning accepts it, as from the command line)
    assert (trainer["strategy"], str(trainer["devices"]), trainer["num_nodes"]) == ("ddp", "4", 2)
    assert config["data"]["class_path"] == "dvo.data.datamodules.KittiDataModule"
    assert config["name"] == "kitti_paper-ddp"
