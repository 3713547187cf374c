"""`dvo predict-seq`: trajectories of whole sequences from a checkpoint, in constant memory.

    dvo predict-seq --ckpt runs/x/checkpoints/last.ckpt --dataset kitti|tum --root ROOT --sequences 06 ...
                    --out DIR [--camera image_0] [--size HxW] [--seq-len 11] [--format kitti|tum]
                    [--chunk 100] [--device cpu] [--save-attention] [--framing camera|resize]
    dvo predict-seq --ckpt weights/kitti-synthetic.ckpt --dataset images --root FRAMES_OR_VIDEO
                    --intrinsics FX,FY,CX,CY --out DIR [--fps 10]

The network is rebuilt from the run's `config.yaml` beside `checkpoints/` (or `--config`), or from a weights
file of `dvo weights pack` alone, its weights loaded with `weights_only=True` (`dvo.inference.load_network`).
Frames are read in chunks of `--chunk` and streamed through the network, so memory stays flat however long the
sequence; sequences without ground truth (KITTI 11-21) work alike. A network trained on rendered frames has a
camera: each sequence's frames are resampled to it (`dvo.data.camera`, `--framing camera`), so any camera's
frames look like training's; otherwise (or `--framing resize`) they are resized to `--size` (default: the
training size). Per sequence `--out` gets `<seq>.txt` (KITTI: one pose per frame; TUM: the frames'
timestamps), `<seq>.json` (frames, seconds, frames/s, resident memory every `RSS_EVERY` frames) and with
`--save-attention` `<seq>_attention.npz` (`dvo.attention`). A user's footage (`--dataset images`: a folder
of frames sorted by name, or a video file; `dvo.data.footage`) needs its camera's `--intrinsics` and gets
`trajectory.txt` (TUM format, times from `--fps`), `trajectory.json` and the top view `trajectory.png`.
`--ckpt` may also be a program of `dvo export` (`.onnx`, `.pt2`, any precision; `dvo.export.predict`): the same
files from the program, its window, size and camera read from its record (no `--config`, the CPU only).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

from dvo.atomic import check_folder
from dvo.cli.arguments import (
    add_sequence_arguments,
    device,
    parse_intrinsics,
    parse_size,
    positive_float,
    positive_int,
)
from dvo.data.camera import pinhole
from dvo.data.footage import DEFAULT_FPS, FOOTAGE, FOOTAGE_FORMAT, open_footage
from dvo.data.select import read
from dvo.data.sequence import FrameSource, SequenceReader
from dvo.errors import ConfigError
from dvo.export.predict import LoadedProgram, is_program, load_program
from dvo.inference import (
    CHUNK,
    LoadedNetwork,
    load_network,
    predict_reader,
    progress_bar,
    write_footage_prediction,
    write_prediction,
)
from dvo.trajectory import FORMATS, file_format

FRAMINGS = ("camera", "resize")  # `--framing`: to the network's camera when it has one, or plainly resized


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ckpt", type=Path, required=True,
                        help="checkpoint of `dvo fit` (last.ckpt, best.ckpt), a weights file (`dvo weights pack`) or "
                             "a program of `dvo export` (.onnx, .pt2)")
    parser.add_argument("--config", type=Path, help="run configuration (default: <run>/config.yaml)")
    add_sequence_arguments(parser, footage=True)
    parser.add_argument("--intrinsics", help=f"--dataset {FOOTAGE}: FX,FY,CX,CY of the footage's camera (pixels)")
    parser.add_argument("--fps", type=positive_float, help=f"--dataset {FOOTAGE}: frame rate (default {DEFAULT_FPS:g})")
    parser.add_argument("--out", type=Path, required=True, help="folder of the output files")
    parser.add_argument("--size", type=parse_size, help="HxW to predict at (default: the run's training size)")
    parser.add_argument("--framing", choices=FRAMINGS, default=FRAMINGS[0],
                        help="frames resampled to the network's camera (when it has one), or plainly resized")
    parser.add_argument("--seq-len", type=int, help="window length T (default: the module's eval_seq_len)")
    parser.add_argument("--format", choices=FORMATS, default="auto", help="file format (auto: the dataset's)")
    parser.add_argument("--chunk", type=positive_int, default=CHUNK, help="frames read at a time")
    parser.add_argument("--device", type=device, default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--save-attention", action="store_true", help="write <seq>_attention.npz")


def check_options(args: argparse.Namespace) -> None:
    """Refuse options that do not fit the dataset: footage takes `--intrinsics` (required) and `--fps`, datasets
    take `--sequences` (required)."""
    if args.seq_len is not None and args.seq_len < 2:
        raise ConfigError(f"--seq-len must be at least 2 (a window of one pair), got {args.seq_len}")
    if args.dataset == FOOTAGE:
        if args.sequences:
            raise ConfigError(f"--sequences is not for --dataset {FOOTAGE}: --root names the one folder or video")
        if args.intrinsics is None:
            raise ConfigError(f"--dataset {FOOTAGE} needs --intrinsics FX,FY,CX,CY, the footage's camera in pixels")
        return
    if not args.sequences:
        raise ConfigError(f"--dataset {args.dataset} needs --sequences (KITTI ids such as 06, or TUM folder names)")
    for option in ("intrinsics", "fps"):
        if getattr(args, option) is not None:
            raise ConfigError(f"--{option} is for --dataset {FOOTAGE}; {args.dataset} sequences carry their own")


def readers(args: argparse.Namespace, network: LoadedNetwork | LoadedProgram,
            K: np.ndarray | None) -> Iterator[FrameSource]:
    """The reader of each sequence the options name (footage: of camera `K`), at the network's camera or size."""
    size, camera = network.framing(args.size, args.framing == "camera")
    if K is not None:
        yield open_footage(args.root, K, args.fps or DEFAULT_FPS, size, camera)
        return
    for name in args.sequences:
        yield SequenceReader(read(args.dataset, args.root, name, args.camera), size, camera=camera)


def run(args: argparse.Namespace) -> int:
    check_options(args)
    check_folder(args.out)
    K = pinhole(*parse_intrinsics(args.intrinsics)) if args.dataset == FOOTAGE else None
    network: LoadedNetwork | LoadedProgram
    if is_program(args.ckpt):
        network = load_program(args.ckpt, args.config, args.device)
    else:
        network = load_network(args.ckpt, args.config, args.device or ("cuda" if torch.cuda.is_available() else "cpu"))
    with progress_bar() as progress:
        for reader in readers(args, network, K):
            prediction = predict_reader(network.module, reader, args.seq_len, args.chunk, args.save_attention,
                                        progress)
            if args.dataset == FOOTAGE:
                fmt = FOOTAGE_FORMAT if args.format == "auto" else args.format
                path = write_footage_prediction(args.out, reader.name, prediction, fmt)
            else:
                path = write_prediction(args.out, reader.name, prediction, file_format(args.format, args.dataset))
            progress.console.print(f"{reader.name}: {len(reader)} poses -> {path} "
                                   f"({len(reader) / prediction.seconds:.1f} frames/s)")
    return 0
