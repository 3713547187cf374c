"""`dvo baseline`: classic monocular feature-based visual odometry with OpenCV (the tables' VISO2-M role).

    dvo baseline --dataset kitti|tum --root ROOT --sequences 06 ... --out DIR [--camera image_2]
                 [--size HxW] [--features N] [--detector fast|orb] [--lost-policy constant_velocity|identity]
                 [--lost-fraction 0.2]

The method, its statuses and the lost-frame policies: `dvo.baseline`. Outputs per sequence in `--out`:
`<seq>.txt` (KITTI pose file, or TUM file with the frames' timestamps) and `<seq>.json` (status summary,
per-frame status and metrics); a table of the metrics is printed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.baseline import (
    DETECTORS,
    LOST_POLICIES,
    TABLE_WIDTH,
    BaselineConfig,
    evaluate,
    results_table,
    run_baseline,
    write_result,
)
from dvo.cli.arguments import add_sequence_arguments, parse_size
from dvo.console import console as command_console
from dvo.data.select import read
from dvo.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = BaselineConfig()
    add_sequence_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, help="folder for <seq>.txt and <seq>.json")
    parser.add_argument("--size", type=parse_size, help="HxW to track at (default: native)")
    parser.add_argument("--features", type=int, default=defaults.features, help="keypoints per frame")
    parser.add_argument("--detector", choices=DETECTORS, default=defaults.detector)
    parser.add_argument("--patch-size", type=int, default=defaults.patch_size, help="ORB patch and border, px")
    parser.add_argument("--max-depth", type=float, default=defaults.max_depth,
                        help="farthest point of the cheirality test, baselines (OpenCV: 50)")
    parser.add_argument("--lost-policy", choices=LOST_POLICIES, default=defaults.lost_policy)
    parser.add_argument("--lost-fraction", type=float, default=defaults.lost_fraction,
                        help="mark a sequence 'lost track' above this fraction of lost frames")


def check_out(out: Path, root: Path, names: list[str]) -> None:
    """Refuse an `--out` inside the dataset (it holds the ground truth: `<root>/poses/06.txt` is `06.txt` of
    `--out <root>/poses`), a file, or a `<seq>.txt` there that an earlier `dvo baseline` did not write (it has
    no `<seq>.json` beside it)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: --out is a file, not a folder")
    if out.resolve().is_relative_to(root.resolve()):
        raise ConfigError(f"{out}: --out lies inside the dataset --root {root}; the trajectories would be written "
                          "among its files (the ground truth among them); choose a folder outside it")
    for name in names:
        if (out / f"{name}.txt").exists() and not (out / f"{name}.json").is_file():
            raise ConfigError(f"{out / (name + '.txt')}: exists and was not written by dvo baseline (no "
                              f"{name}.json beside it); it would be overwritten; choose another --out")


def run(args: argparse.Namespace) -> int:
    """Run `dvo baseline`; returns the exit status."""
    check_out(args.out, Path(args.root), args.sequences)
    config = BaselineConfig(features=args.features, detector=args.detector, lost_policy=args.lost_policy,
                            lost_fraction=args.lost_fraction, patch_size=args.patch_size, max_depth=args.max_depth)
    console = command_console()
    console.width = max(console.width, TABLE_WIDTH)
    rows = []
    for name in args.sequences:
        sequence = read(args.dataset, args.root, name, args.camera)
        result = run_baseline(sequence, args.size, config)
        metrics = evaluate(result, sequence)
        write_result(args.out, result, metrics)
        rows.append((result, metrics))
        console.print(f"{name}: {len(sequence)} frames, {result.n_lost} lost -> {args.out / (name + '.json')}")
    console.print(results_table(rows, args.dataset))
    return 0
