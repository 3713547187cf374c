"""`dvo export`: the streaming network of a checkpoint as one deployable file.

    dvo export --ckpt RUN_OR_CKPT --format torch-export|onnx --out FILE [--config CONFIG] [--size HxW]
               [--seq-len T] [--dataset NAME]

The network is rebuilt as `dvo predict-seq` rebuilds it and exported as its window step
(`dvo.export.checkpoint`): T uint8 frames in, their T poses relative to the first out, with the target
statistics, the memory thresholds and a `dvo.json` record inside. After writing, the file is loaded and run
on one window of random frames against the eager network, and the largest difference is printed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.cli.arguments import parse_size
from dvo.export.checkpoint import check_export, export_checkpoint
from dvo.export.program import ExportFormat


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ckpt", type=Path, required=True, help="checkpoint of `dvo fit`, or its run directory")
    parser.add_argument("--format", choices=[f.value for f in ExportFormat], required=True)
    parser.add_argument("--out", type=Path, required=True, help="file to write (.pt2 / .onnx)")
    parser.add_argument("--config", type=Path, help="run configuration (default: <run>/config.yaml)")
    parser.add_argument("--size", type=parse_size, help="HxW of the frames (default: the run's training size)")
    parser.add_argument("--seq-len", type=int, help="window length T (default: the module's eval_seq_len)")
    parser.add_argument("--dataset", help="dataset whose memory thresholds apply (runs with memory_thresholds)")


def run(args: argparse.Namespace) -> int:
    path, metadata, step = export_checkpoint(args.ckpt, args.format, args.out, args.config, args.size, args.seq_len,
                                             args.dataset)
    H, W = metadata.image_size
    print(f"{path}: {args.format}, {metadata.mode}, windows of {metadata.window} frames of {H}x{W}, "
          f"max |pose - eager| on random frames {check_export(path, step):.2e}")
    return 0

