"""`dvo export`: the streaming network of a checkpoint as one deployable file.

    dvo export --ckpt RUN_OR_CKPT --format torch-export|onnx --out FILE [--config CONFIG] [--size HxW]
               [--seq-len T] [--dataset NAME] [--precision fp32|bf16|int8] [--calibration-windows N]
               [--data-root DIR] [--float-layers [MODULE ...]] [--calibration-method percentile|minmax|entropy]

The network is rebuilt as `dvo predict-seq` rebuilds it and exported as its window step
(`dvo.export.checkpoint`): T uint8 frames in, their T poses relative to the first out, with the target
statistics, the memory thresholds and a `dvo.json` record inside, in float32, bfloat16 (torch-export, on a CPU
with native bfloat16) or int8 (ONNX, calibrated on N windows of the run's training split, read from the run's
data root or from --data-root: a weights file names the root relative to where it was trained). After writing,
the file is loaded and run on one window of random frames against the eager float32 network, and the largest
difference is printed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.cli.arguments import parse_size, positive_int
from dvo.export.checkpoint import check_export, export_checkpoint
from dvo.export.precision import Precision
from dvo.export.program import ExportFormat
from dvo.export.quantize import (
    CALIBRATION_METHOD,
    CALIBRATION_METHODS,
    CALIBRATION_PERCENTILE,
    CALIBRATION_WINDOWS,
    INT8_FLOAT_LAYERS,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ckpt", type=Path, required=True, help="checkpoint of `dvo fit`, or its run directory")
    parser.add_argument("--format", choices=[f.value for f in ExportFormat], required=True)
    parser.add_argument("--out", type=Path, required=True, help="file to write (.pt2 / .onnx)")
    parser.add_argument("--config", type=Path, help="run configuration (default: <run>/config.yaml)")
    parser.add_argument("--size", type=parse_size, help="HxW of the frames (default: the run's training size)")
    parser.add_argument("--seq-len", type=int, help="window length T (default: the module's eval_seq_len)")
    parser.add_argument("--dataset", help="dataset whose memory thresholds apply (runs with memory_thresholds)")
    parser.add_argument("--precision", choices=[p.value for p in Precision], default=Precision.FP32.value,
                        help="arithmetic of the program: bf16 as torch-export, int8 as onnx")
    parser.add_argument("--calibration-windows", type=positive_int, default=CALIBRATION_WINDOWS,
                        help=f"int8: windows of the training split it is calibrated on ({CALIBRATION_WINDOWS})")
    parser.add_argument("--float-layers", nargs="*", metavar="MODULE",
                        help="int8: the network's modules whose convolutions stay float32, by name or prefix "
                             f"(default: {' '.join(INT8_FLOAT_LAYERS) or 'none, all int8'})")
    parser.add_argument("--calibration-method", choices=list(CALIBRATION_METHODS),
                        help=f"int8: the activation ranges (default {CALIBRATION_METHOD}: the "
                             f"{CALIBRATION_PERCENTILE:g}th percentile of the calibration windows)")
    parser.add_argument("--data-root", type=Path,
                        help="int8: the run's data root (data.init_args.root; for rendered data also the rendered "
                             "dataset's folder), where the training split is (default: the run's, from here)")


def run(args: argparse.Namespace) -> int:
    path, metadata, step = export_checkpoint(args.ckpt, args.format, args.out, args.config, args.size, args.seq_len,
                                             args.dataset, args.precision, args.calibration_windows,
                                             args.data_root, args.float_layers, args.calibration_method)
    H, W = metadata.image_size
    calibrated = "" if metadata.calibration is None else f" calibrated on {metadata.calibration['windows']} windows,"
    print(f"{path}: {args.format} {metadata.precision},{calibrated} {metadata.mode}, windows of {metadata.window} "
          f"frames of {H}x{W}, max |pose - float32 eager| on random frames {check_export(path, step):.2e}")
    return 0

