"""The `dvo` command.

`dvo fit | validate | test | predict` are LightningCLI subcommands (`dvo.lit.cli`); every other
subcommand is a module with `main(argv) -> int`, registered in `COMMANDS` and imported lazily so
that `dvo evaluate` does not pay for importing Lightning.
"""

from __future__ import annotations

import importlib
import sys

from dvo.errors import DvoError

LIGHTNING_COMMANDS = ("fit", "validate", "test", "predict")

COMMANDS: dict[str, tuple[str, str]] = {
    "evaluate": ("dvo.evaluate", "evaluate an estimated trajectory against ground truth (KITTI / TUM)"),
    "synth": ("dvo.data.synth_cli", "render a synthetic dataset in the KITTI or TUM layout"),
    "data": ("dvo.data.prepare_cli", "`dvo data prepare`: build the frame cache of a dataset"),
    "predict-seq": ("dvo.predict_cli", "predict whole sequences from a checkpoint, streaming, constant memory"),
    "demo": ("dvo.demo", "the main job: synthesise, train the demo preset, evaluate"),
    "sweep": ("dvo.sweep", "run a grid of runs from conf/sweeps/NAME.yaml"),
    "tune": ("dvo.tune", "hyperparameter search with Optuna"),
    "report": ("dvo.report", "paper-style tables and plots from run directories"),
    "baseline": ("dvo.baseline", "classic monocular feature-based VO (OpenCV)"),
}


def _usage() -> str:
    lines = ["usage: dvo COMMAND [options]", "", "commands:"]
    for name in LIGHTNING_COMMANDS:
        lines.append(f"  {name:<10} LightningCLI {name} (dvo {name} --help)")
    for name, (_, summary) in COMMANDS.items():
        lines.append(f"  {name:<10} {summary}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run one `dvo` subcommand; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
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


if __name__ == "__main__":
    sys.exit(main())
