"""`dvo predict-seq`: trajectories of whole sequences from a checkpoint, in constant memory.

    dvo predict-seq --ckpt runs/x/checkpoints/last.ckpt --dataset kitti|tum --root ROOT --sequences 06 ...
                    --out DIR [--camera image_0] [--size HxW] [--seq-len 11] [--format kitti|tum]
                    [--chunk 100] [--device cpu] [--save-attention]

The network is rebuilt from the run's `config.yaml` beside `checkpoints/` (or `--config`), its weights
loaded from the checkpoint (`weights_only=True`, `dvo.inference.load_module`). Frames are read in chunks of
`--chunk` and streamed through the network, so memory stays flat however long the sequence; sequences
without ground truth (KITTI 11-21) work alike. Per sequence `--out` gets `<seq>.txt` (KITTI: one pose per
frame; TUM: the frames' timestamps), `<seq>.json` (frames, seconds, frames/s, resident memory every
`RSS_EVERY` frames) and with `--save-attention` `<seq>_attention.npz` (`dvo.attention`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from dvo.cli.arguments import add_sequence_arguments, parse_size, positive_int
from dvo.data.select import read
from dvo.data.sequence import SequenceReader
from dvo.errors import ConfigError
from dvo.inference import CHUNK, load_run, predict_reader, progress_bar, trained_size, write_prediction
from dvo.trajectory import FORMATS, file_format


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ckpt", type=Path, required=True, help="checkpoint of `dvo fit` (last.ckpt, best.ckpt)")
    parser.add_argument("--config", type=Path, help="run configuration (default: <run>/config.yaml)")
    add_sequence_arguments(parser)
    parser.add_argument("--out", type=Path, required=True, help="folder of the output files")
    parser.add_argument("--size", type=parse_size, help="HxW to predict at (default: the run's training size)")
    parser.add_argument("--seq-len", type=int, help="window length T (default: the module's eval_seq_len)")
    parser.add_argument("--format", choices=FORMATS, default="auto", help="file format (auto: the dataset's)")
    parser.add_argument("--chunk", type=positive_int, default=CHUNK, help="frames read at a time")
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    parser.add_argument("--save-attention", action="store_true", help="write <seq>_attention.npz")


def run(args: argparse.Namespace) -> int:
    if args.seq_len is not None and args.seq_len < 2:
        raise ConfigError(f"--seq-len must be at least 2 (a window of one pair), got {args.seq_len}")
    module, raw = load_run(args.ckpt, args.config, args.device)
    size = args.size or trained_size(raw)
    with progress_bar() as progress:
        for name in args.sequences:
            reader = SequenceReader(read(args.dataset, args.root, name, args.camera), size)
            prediction = predict_reader(module, reader, args.seq_len, args.chunk, args.save_attention, progress)
            path = write_prediction(args.out, name, prediction, file_format(args.format, args.dataset))
            progress.console.print(f"{name}: {len(reader)} poses -> {path} "
                                   f"({len(reader) / prediction.seconds:.1f} frames/s)")
    return 0

