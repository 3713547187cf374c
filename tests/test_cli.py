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
    from dvo.cli import COMMANDS, command_module

    page = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    listed = dict(re.findall(r"^\| `dvo ([a-z-]+)(?: prepare| pack)?` \| `([\w.]+)`", page, re.MULTILINE))
    assert listed == {name: command_module(name).__name__ for name in COMMANDS}


def _imports(path: Path) -> set[str]:
    """The dvo modules a source file imports (`import a.b`, `from a.b import c` as a.b and a.b.c)."""
    import ast

    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module, *(f"{node.module}.{alias.name}" for alias in node.names)}
    return {name for name in names if name == "dvo" or name.startswith("dvo.")}


def test_the_command_line_is_imported_by_nothing_and_no_command_imports_another():
    """Library code never reaches up into `dvo.cli`; a command uses the library and the shared argument types."""
    from dvo.cli import COMMANDS, command_module

    package = Path(__file__).parents[1] / "dvo"
    commands = {command_module(name).__name__ for name in COMMANDS}
    for path in sorted(package.rglob("*.py")):
        module = ".".join(path.relative_to(package.parent).with_suffix("").parts)
        imported = {name for name in _imports(path) if name == "dvo.cli" or name.startswith("dvo.cli.")}
        if not module.startswith("dvo.cli"):
            assert not imported, f"{path} imports the command line: {sorted(imported)}"
        elif module in commands:
            others = {name for name in imported if not name.startswith("dvo.cli.arguments")}
            assert not others, f"{path} imports other commands: {sorted(others)}"


@pytest.mark.parametrize("name", ["evaluate", "synth", "data", "predict-seq", "export", "weights", "demo", "sweep",
                                  "tune", "report", "baseline"])
def test_every_command_follows_the_convention(name, capsys):
    """Each registered command has a docstring, `add_arguments` and `run`, and answers `--help`."""
    from dvo.cli import COMMANDS, command_module, main

    module = command_module(name)
    assert name in COMMANDS and module.__doc__ and callable(module.add_arguments) and callable(module.run)
    with pytest.raises(SystemExit) as exit_:
        main([name, "--help"])
    assert exit_.value.code == 0 and f"usage: dvo {name}" in capsys.readouterr().out


def test_fit_arguments_go_after_the_separator_only(tmp_path, capsys):
    """`dvo sweep FILE --trainer.x` is refused (dvo fit's options go after `--`); a command that starts no runs
    refuses `--` arguments."""
    from dvo.cli import main

    sweep = tmp_path / "s.yaml"
    sweep.write_text("name: s\nconfigs: [conf/demo.yaml]\ngrid:\n  seed_everything: [0]\n")
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", str(sweep), "--dry-run", "--trainer.max_steps", "3"])
    assert exit_.value.code == 2 and "unrecognized arguments: --trainer.max_steps 3" in capsys.readouterr().err
    assert main(["sweep", str(sweep), "--dry-run", "--runs-dir", str(tmp_path / "runs"), "--",
                 "--trainer.max_steps", "3"]) == 0
    assert "--trainer.max_steps 3" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--format", "kitti", "--", "--gt", "x"])
    assert exit_.value.code == 2 and "unrecognized arguments" in capsys.readouterr().err


def test_data_prepare_does_not_import_lightning():
    """`dvo data prepare` (a frame cache) and its options need neither Lightning nor the DataModules."""
    code = ("import sys; from dvo.cli import command_module, parser_of; parser_of('data', command_module('data')); "
            "print('lightning' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize(("given", "seen"), [(None, "1"), ("0", "0")])
def test_dvo_puts_torch_tensors_on_huge_pages_unless_told_otherwise(given, seen) -> None:
    """`dvo` sets THP_MEM_ALLOC_ENABLE before torch starts (a 256x384 training step otherwise spends a third of
    its time faulting in 4 KiB pages), and keeps a value the user set."""
    env = {k: v for k, v in os.environ.items() if k != "THP_MEM_ALLOC_ENABLE"}
    if given is not None:
        env["THP_MEM_ALLOC_ENABLE"] = given
    code = "import os, dvo.cli, torch; print(os.environ['THP_MEM_ALLOC_ENABLE'])"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == seen
