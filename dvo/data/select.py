"""Choosing sequences on the command line: `--dataset kitti|tum --root R --sequences ... [--camera]`."""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.data import kitti
from dvo.data.sequence import Sequence
from dvo.datasets import PROFILES, profile

DATASETS = tuple(PROFILES)


def add_sequence_arguments(parser: argparse.ArgumentParser) -> None:
    """The options naming the sequences a command reads."""
    parser.add_argument("--dataset", choices=DATASETS, required=True)
    parser.add_argument("--root", type=Path, required=True,
                        help="KITTI odometry root (sequences/, poses/) or folder of TUM rgbd_dataset_* folders")
    parser.add_argument("--sequences", nargs="+", required=True, help="KITTI ids (06) or TUM folder names")
    parser.add_argument("--camera", default="image_2", choices=kitti.CAMERAS, help="KITTI camera folder")


def read(dataset: str, root: Path, name: str, camera: str) -> Sequence:
    """One sequence of `root`: KITTI `root/sequences/<name>`, TUM folder `root/<name>` (frames without ground
    truth dropped)."""
    return profile(dataset).read_sequence(root, name, camera, "drop")
