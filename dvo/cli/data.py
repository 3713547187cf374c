"""`dvo data prepare`: build the frame cache of a dataset's sequences (also done on first use).

A cache that is up to date is verified against its manifest's checksum; one that is stale, truncated or
damaged is rebuilt, and the line of the sequence says why (`dvo.data.cache`).

    dvo data prepare --dataset kitti --root data/kitti --size 384x1280 [--sequences 00 02] [--camera image_2]
    dvo data prepare --dataset tum --root data/tum --size 384x512 [--sequences rgbd_dataset_freiburg1_rpy]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from dvo.cli.arguments import parse_size
from dvo.data import tum
from dvo.data.cache import DEFAULT_CACHE_DIR, FrameCache
from dvo.data.sequence import Sequence
from dvo.datasets import PROFILES, profile
from dvo.names import check_name


def _read(args: argparse.Namespace, name: str) -> Sequence:
    return profile(args.dataset).read_sequence(Path(args.root), name, args.camera, args.missing_gt)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="command", required=True)
    prepare = commands.add_parser("prepare", help="build the frame cache")
    prepare.add_argument("--dataset", choices=tuple(PROFILES), required=True, help="layout of the root")
    prepare.add_argument("--root", required=True, help="KITTI `dataset` folder or the folder of TUM sequences")
    prepare.add_argument("--size", type=parse_size, required=True, help="frame size HxW of the cache")
    prepare.add_argument("--sequences", nargs="*", type=check_name, default=None,
                         help="sequence names (default: all found)")
    prepare.add_argument("--camera", default="image_2", help="KITTI camera folder")
    prepare.add_argument("--missing-gt", choices=tum.MISSING_GT_POLICIES, default="drop",
                         help="TUM frames without ground truth: drop them (reported) or fail")
    prepare.add_argument("--cache-dir", default=DEFAULT_CACHE_DIR, help="cache folder")


def run(args: argparse.Namespace) -> int:
    names = args.sequences or profile(args.dataset).list_sequences(Path(args.root))
    cache = FrameCache(args.cache_dir)
    for name in names:
        start = time.perf_counter()
        sequence = _read(args, name)
        if problem := cache.problem(sequence, args.size, checksum=True):
            data = cache.build(sequence, args.size)
            state = f"built in {time.perf_counter() - start:.1f} s: {problem}"
        else:
            data, state = cache.get(sequence, args.size), "up to date, checksum verified"
        print(f"{args.dataset} {name}: {len(sequence)} frames at {args.size[0]}x{args.size[1]} -> {data} ({state})")
    return 0
