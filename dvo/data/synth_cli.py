"""`dvo synth`: render a synthetic dataset in the KITTI or TUM layout.

    dvo synth --out data/synthetic/kitti --layout kitti --sequences 3 --frames 300 --size 64x192 \\
        --seed 0 --motion car [--textureless-fraction 0.1]
"""

from __future__ import annotations

import argparse
import time

from dvo.data.images import parse_size
from dvo.data.synthetic import LAYOUTS, MOTIONS, generate


def _fraction(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must lie in [0, 1], got {text}")
    return value


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dvo synth", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="dataset root to write")
    parser.add_argument("--layout", choices=LAYOUTS, default="kitti", help="on-disk layout to mimic")
    parser.add_argument("--sequences", type=_positive, default=3, help="number of sequences")
    parser.add_argument("--frames", type=_positive, default=300, help="frames per sequence")
    parser.add_argument("--size", type=parse_size, default=(64, 192), help="image size HxW")
    parser.add_argument("--seed", type=int, default=0, help="seed of everything random")
    parser.add_argument("--motion", choices=sorted(MOTIONS), default="car",
                        help="car: street scene, 10 Hz; handheld: room, 30 Hz, abrupt jumps")
    parser.add_argument("--textureless-fraction", type=_fraction, default=0.0,
                        help="share of each sequence (one stretch) rendered in flat colours")
    return parser


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    folders = generate(args.out, args.layout, args.sequences, args.frames, args.size, args.seed, args.motion,
                       args.textureless_fraction)
    print(f"dvo synth: wrote {len(folders)} sequences x {args.frames} frames ({args.layout} layout) to {args.out}"
          f" in {time.perf_counter() - start:.1f} s")
    return 0
