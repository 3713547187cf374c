"""The sequences a command names (`--dataset kitti|tum --root R --sequences ... [--camera]`, `dvo.cli.arguments`)."""

from __future__ import annotations

from pathlib import Path

from dvo.data.sequence import Sequence
from dvo.datasets import profile


def read(dataset: str, root: Path, name: str, camera: str) -> Sequence:
    """One sequence of `root`: KITTI `root/sequences/<name>`, TUM folder `root/<name>` (frames without ground
    truth dropped)."""
    return profile(dataset).read_sequence(root, name, camera, "drop")
