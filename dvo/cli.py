"""The `dvo` command.

`dvo fit | validate | test | predict` are LightningCLI subcommands (`dvo.lit.cli`); every other
subcommand is a module with `main(argv) -> int`, registered in `COMMANDS` and imported lazily so
that `dvo evaluate` does not pay for importing Lightning.

A closed standard output (`dvo evaluate ... | head -1`) is not an error of the command: once a write meets
the closed pipe, stdout is pointed at `os.devnull` (the recipe of the Python docs' note on SIGPIPE) and the
command carries on without output, so the files it writes after printing (`--json`, plots, checkpoints)
are still written; then `dvo` exits quietly with 141, the shell's status of a command stopped by SIGPIPE.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from dvo.errors import DvoError

LIGHTNING_COMMANDS = ("fit", "validate", "test", "predict")

COMMANDS: dict[str, tuple[str, str]] = {
    "evaluate": ("dvo.evaluate", "evaluate an estimated trajectory against ground truth (KITTI / TUM)"),
    "synth": ("dvo.data.synth_cli", "render a synthetic dataset in the KITTI or TUM layout"),
    "data": ("dvo.data.prepare_cli", "`dvo data prepare`: build the frame cache of a dataset"),
    "predict-seq": ("dvo.predict_cli", "predict whole sequences from a checkpoint, streaming, constant memory"),
    "export": ("dvo.export.cli", "the streaming network as one deployable file (torch.export .pt2 or ONNX)"),
    "demo": ("dvo.demo", "the main job: synthesise, train the demo preset, evaluate"),
    "sweep": ("dvo.sweep", "run a grid of runs from conf/sweeps/NAME.yaml, locally or as a SLURM array job"),
    "tune": ("dvo.tune", "hyperparameter search with Optuna"),
    "report": ("dvo.report", "paper-style tables and plots from run directories"),
    "baseline": ("dvo.baseline", "classic monocular feature-based VO (OpenCV)"),
}


CLOSED_STDOUT_STATUS = 128 + 13  # 128 + SIGPIPE, as a shell reports a process that SIGPIPE stopped


class _ClosedPipeGuard:
    """Stands for `sys.stdout`: a write or flush that meets a closed pipe points the descriptor at
    `os.devnull` and is done again there, so the command goes on; `closed` says whether that happened."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.closed = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)

    def _guarded(self, call: Callable[..., Any], *args: Any) -> Any:
        try:
            return call(*args)
        except BrokenPipeError:
            self.closed = True
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)
            return call(*args)

    def write(self, text: str) -> int:
        return self._guarded(self.stream.write, text)

    def flush(self) -> None:
        self._guarded(self.stream.flush)


@contextmanager
def _guarded_stdout() -> Iterator[_ClosedPipeGuard]:
    """`sys.stdout` behind a `_ClosedPipeGuard` (flushed through it at the end, then restored)."""
    guard = _ClosedPipeGuard(sys.stdout)
    sys.stdout = guard
    try:
        yield guard
    finally:
        guard.flush()
        sys.stdout = guard.stream


def _usage() -> str:
    lines = ["usage: dvo COMMAND [options]", "", "commands:"]
    for name in LIGHTNING_COMMANDS:
        lines.append(f"  {name:<10} LightningCLI {name} (dvo {name} --help)")
    for name, (_, summary) in COMMANDS.items():
        lines.append(f"  {name:<10} {summary}")
    return "\n".join(lines)


def _run(argv: list[str]) -> int:
    """Run the subcommand `argv[0]` with its arguments; returns the exit status."""
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, rest = argv[0], argv[1:]
    try:
        if name in LIGHTNING_COMMANDS:
            from dvo.lit.cli import lightning_main

            return lightning_main([name, *rest])
        if name not in COMMANDS:
            print(f"dvo: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
            return 2
        module = importlib.import_module(COMMANDS[name][0])
        return int(module.main(rest) or 0)
    except DvoError as err:
        print(f"dvo {name}: error: {err}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    """Run one `dvo` subcommand; returns the exit status (`CLOSED_STDOUT_STATUS` after a closed stdout)."""
    with _guarded_stdout() as stdout:
        status = _run(list(sys.argv[1:] if argv is None else argv))
    return CLOSED_STDOUT_STATUS if stdout.closed and status == 0 else status


if __name__ == "__main__":
    sys.exit(main())
