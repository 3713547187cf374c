"""Argument types and option groups shared by the `dvo` subcommands (light: `dvo evaluate` imports no torch)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from dvo.datasets import PROFILES
from dvo.errors import ConfigError
from dvo.names import check_name

DATASETS = tuple(PROFILES)  # `--dataset`: the registry's names


def parse_size(text: str) -> tuple[int, int]:
    """`"HxW"` -> `(H, W)`; an `ArgumentTypeError` saying why on anything else (argparse's usage error)."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.lstrip("-").isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"{text!r}: a size is HxW, two whole numbers of pixels (64x192)")
    height, width = int(parts[0]), int(parts[1])
    if min(height, width) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: the height and the width must be at least 1 pixel")
    return height, width


def dashed_values(argv: list[str]) -> list[str]:
    """`argv` with a value that starts with a dash but is no negative number joined to its option (`--size -32x64`
    -> `--size=-32x64`): argparse would read it as an option and say only "expected one argument"."""
    joined: list[str] = []
    for arg in argv:
        previous = joined[-1] if joined else ""
        if re.match(r"-\d", arg) and not re.fullmatch(r"-[\d.]+(e-?\d+)?", arg) and previous.startswith("--") \
                and "=" not in previous:
            joined[-1] = f"{previous}={arg}"
        else:
            joined.append(arg)
    return joined


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (a seed)."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def positive_float(text: str) -> float:
    """A number > 0."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """A number >= 0."""
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def fraction(text: str) -> float:
    """A number in [0, 1]."""
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must lie in [0, 1], got {text}")
    return value


def device(text: str) -> str:
    """A torch device this machine has (`cpu`, `cuda`, `cuda:1`); ConfigError (one line) for a name torch does
    not know, or CUDA where there is none."""
    import torch  # only for the commands that run a network

    try:
        found = torch.device(text)
    except RuntimeError:
        raise ConfigError(f"--device {text!r}: not a torch device (cpu, cuda, cuda:1, mps)") from None
    if found.type == "cuda":
        if torch.version.cuda is None:
            raise ConfigError(f"--device {text}: this torch ({torch.__version__}) is built for the CPU only; "
                              "use --device cpu")
        if (found.index or 0) >= torch.cuda.device_count():  # none visible: a count of 0
            raise ConfigError(f"--device {text}: this machine has {torch.cuda.device_count()} CUDA GPU(s)")
    return text


INTRINSICS = ("FX", "FY", "CX", "CY")  # `--intrinsics FX,FY,CX,CY`, pixels


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    """`"FX,FY,CX,CY"` -> four positive numbers; ConfigError (one line, exit status 2) on anything else."""
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        values = ()
    if len(values) != len(INTRINSICS) or not all(0 < v < float("inf") for v in values):
        raise ConfigError(f"--intrinsics {text!r}: expected 4 positive numbers {','.join(INTRINSICS)} in pixels "
                          "(KITTI 06: 707.0912,707.0912,601.8873,183.1104)")
    return values[0], values[1], values[2], values[3]


def add_sequence_arguments(parser: argparse.ArgumentParser, footage: bool = False) -> None:
    """The options naming the sequences a command reads (`dvo.data.select.read` reads them); with `footage`
    also `--dataset images` (`dvo.data.footage`), for which `--sequences` is left out: the command checks it."""
    from dvo.data.footage import FOOTAGE
    from dvo.data.kitti import CAMERAS  # torch: only for the commands that read frames

    parser.add_argument("--dataset", choices=(*DATASETS, FOOTAGE) if footage else DATASETS, required=True)
    parser.add_argument("--root", type=Path, required=True,
                        help="KITTI odometry root (sequences/, poses/) or folder of TUM rgbd_dataset_* folders"
                        + (f"; with --dataset {FOOTAGE}: a folder of frames or a video file" if footage else ""))
    parser.add_argument("--sequences", nargs="+", type=check_name, required=not footage,
                        help="KITTI ids (06) or TUM folder names" + (f" (not with {FOOTAGE})" if footage else ""))
    parser.add_argument("--camera", default="image_2", choices=CAMERAS, help="KITTI camera folder")
