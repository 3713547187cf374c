"""`dvo weights pack`: a checkpoint of `dvo fit` as a self-contained weights file (no run folder needed).

    dvo weights pack --ckpt runs/demo/checkpoints/last.ckpt --out weights/kitti-synthetic.ckpt [--config CONFIG]

The file holds the network's float32 tensors, its run configuration, the camera of its training frames and
where it came from (`dvo.weights`); `dvo predict-seq --ckpt FILE` and `dvo export --ckpt FILE` read it alone.
Prints the file's size and SHA-256.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.weights import pack_weights

MEGABYTE = 1e6


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="command", required=True)
    pack = commands.add_parser("pack", help="write the weights file of a checkpoint")
    pack.add_argument("--ckpt", type=Path, required=True, help="checkpoint of `dvo fit`, or its run folder")
    pack.add_argument("--out", type=Path, required=True, help="the weights file to write (weights/NAME.ckpt)")
    pack.add_argument("--config", type=Path, help="run configuration (default: <run>/config.yaml)")


def run(args: argparse.Namespace) -> int:
    packed = pack_weights(args.ckpt, args.out, args.config)
    print(f"{packed.path}: {packed.size / MEGABYTE:.1f} MB ({packed.size} bytes), sha256 {packed.sha256}")
    return 0
