"""The `dvo` command: one module per subcommand in this package, one convention.

`dvo fit | validate | test | predict` are LightningCLI's subcommands (`dvo.lit.cli`: jsonargparse, the run's
config files and dotted flags). Every other subcommand is a module `dvo.cli.<name>` (`predict-seq`:
`dvo.cli.predict_seq`) whose docstring's first paragraph is its help text, with

    add_arguments(parser: argparse.ArgumentParser) -> None
    run(args: argparse.Namespace) -> int      # the exit status

The modules are imported lazily, so that `dvo evaluate` does not pay for importing Lightning, and only
here: nothing outside `dvo.cli` imports it (tests/test_cli_layout.py walks the imports). A command that
starts `dvo fit` runs (`sweep`, `tune`, `demo`) sets `FIT_ARGUMENTS = True`: the arguments after the first
`--` go to every run's `dvo fit` as `args.fit_args` (`dvo sweep FILE -- --trainer.max_steps 50`); other
commands take nothing after `--`. A `DvoError` is the one error boundary: `dvo CMD: error: ...` and exit
status 2 (a `UsageError` also prints the command's usage line; a `RunInUseError`, a run another process holds, 75);
so is a `DvoError` that a library wrapped in its own exception (jsonargparse, when a model refuses its options),
and a write that a library made on a full or read-only disk (`dvo.atomic.write_error`). Nothing a user can get
wrong ends in a traceback; one that is left is a bug of dvo.

A closed standard output (`dvo evaluate ... | head -1`) is not an error of the command: once a write meets
the closed pipe, stdout is pointed at `os.devnull` (the recipe of the Python docs' note on SIGPIPE) and the
command carries on without output, so the files it writes after printing (`--json`, plots, checkpoints)
are still written; then `dvo` exits quietly with 141, the shell's status of a command stopped by SIGPIPE.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any, TextIO

from dvo.atomic import write_error
from dvo.cli.arguments import dashed_values
from dvo.errors import DvoError, UsageError, dvo_cause
from dvo.quiet import quiet

# PyTorch's CPU tensors of 2 MiB and more on transparent huge pages, unless the environment says otherwise: read
# once when torch starts, so set before any command imports it (and inherited by the runs a sweep launches).
# A training step allocates its activations afresh, and on 4 KiB pages the kernel faults in and zeroes each
# (a third of a 256x384 stage-1 step's time on the CPU; `make bench`'s pages suite; docs/training.md).
os.environ.setdefault("THP_MEM_ALLOC_ENABLE", "1")

LIGHTNING_COMMANDS = ("fit", "validate", "test", "predict")

COMMANDS: dict[str, str] = {  # name -> one-line summary; the module is dvo.cli.<name, - as _>
    "evaluate": "evaluate an estimated trajectory against ground truth (KITTI / TUM)",
    "synth": "render a synthetic dataset in the KITTI or TUM layout",
    "data": "`dvo data prepare`: build the frame cache of a dataset",
    "predict-seq": "predict whole sequences from a checkpoint, streaming, constant memory",
    "export": "the streaming network as one deployable file (torch.export .pt2 or ONNX)",
    "weights": "`dvo weights pack`: a checkpoint as a self-contained weights file",
    "demo": "the main job: synthesise, train the demo preset, evaluate",
    "sweep": "run a grid of runs from conf/sweeps/NAME.yaml, locally or as a SLURM array job",
    "tune": "hyperparameter search with Optuna",
    "report": "paper-style tables and plots from run directories",
    "baseline": "classic monocular feature-based VO (OpenCV)",
}
FIT_SEPARATOR = "--"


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
    for name, summary in COMMANDS.items():
        lines.append(f"  {name:<10} {summary}")
    return "\n".join(lines)


def command_module(name: str) -> ModuleType:
    """The module of the subcommand `name` (a key of COMMANDS)."""
    return importlib.import_module(f"{__name__}.{name.replace('-', '_')}")


def parser_of(name: str, module: ModuleType) -> argparse.ArgumentParser:
    """The argument parser of the subcommand `name`: its module's docstring and `add_arguments`."""
    doc = (module.__doc__ or "").strip()
    parser = argparse.ArgumentParser(prog=f"dvo {name}", description=doc.split("\n\n")[0],
                                     epilog="arguments after -- go to every run's `dvo fit`"
                                     if getattr(module, "FIT_ARGUMENTS", False) else None)
    module.add_arguments(parser)
    return parser


def _command(name: str, argv: list[str]) -> int:
    """Parse `argv` with the subcommand's parser and run it."""
    module = command_module(name)
    parser = parser_of(name, module)
    takes_fit = getattr(module, "FIT_ARGUMENTS", False)
    cut = argv.index(FIT_SEPARATOR) if takes_fit and FIT_SEPARATOR in argv else len(argv)
    args = parser.parse_args(dashed_values(argv[:cut]))
    if takes_fit:
        args.fit_args = argv[cut + 1 :]
    try:
        return int(module.run(args))
    except UsageError as err:
        parser.error(str(err))  # usage line, message, exit status 2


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
        return _command(name, rest)
    except DvoError as err:
        return _error(name, err)
    except Exception as err:  # a mistake a library wrapped (jsonargparse building the model), or a write it made
        if (error := dvo_cause(err) or write_error(err)) is None:  # (Lightning's logs) on a full or read-only disk
            raise
        return _error(name, error)


def _error(name: str, err: DvoError) -> int:
    """`dvo CMD: error: ...` on stderr, after the short usage line of a Lightning subcommand's options that do
    not parse (`UsageError`); returns the error's exit status."""
    if isinstance(err, UsageError) and name in LIGHTNING_COMMANDS:
        print(f"usage: dvo {name} [--config FILE] [--KEY VALUE ...]  (dvo {name} --help lists them)", file=sys.stderr)
    print(f"dvo {name}: error: {err}", file=sys.stderr)
    return err.status


def main(argv: list[str] | None = None) -> int:
    """Run one `dvo` subcommand; returns the exit status (`CLOSED_STDOUT_STATUS` after a closed stdout)."""
    with _guarded_stdout() as stdout, quiet():
        status = _run(list(sys.argv[1:] if argv is None else argv))
    return CLOSED_STDOUT_STATUS if stdout.closed and status == 0 else status

