"""`dvo report`: the paper's tables and plots from run directories and sweeps.

    dvo report RUN_OR_SWEEP_DIR ... --out DIR [--baseline DIR] [--baseline-label NAME] [--attention]
                                          [--plot-seed S]

Inputs are run directories (`runs/<name>/` with `results.json`) or sweep outputs (`runs/<sweep>/summary.csv`),
`--baseline` adds the outputs of `dvo baseline --out DIR`. What is written to `--out` (`report.md`, a CSV per
table, the plots): `dvo.report`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.report import build_report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("inputs", nargs="+", type=Path, help="run directories and sweep output folders")
    parser.add_argument("--out", type=Path, required=True, help="folder of the report")
    parser.add_argument("--baseline", type=Path, help="output folder of `dvo baseline` to include")
    parser.add_argument("--baseline-label", default="baseline", help="row name of the baseline")
    parser.add_argument("--attention", action="store_true", help="attention and salience pictures of each run")
    parser.add_argument("--plot-seed", help="plot only the sweep cells of this seed (and methods without one)")


def run(args: argparse.Namespace) -> int:
    report = build_report(args.inputs, args.out, args.baseline, args.baseline_label, args.attention, args.plot_seed)
    print(f"dvo report: {report}")
    return 0

