"""Which translation axes a trained network reads: per-axis correlation of its frame-to-frame translation with
the truth's, the speed correlation in thirds of the true rotation, and how much of each sideways / vertical
translation error follows the turn that moves the image alike (study/notebook.md, "TUM layout").

    .venv/bin/python study/scripts/translation_axes.py --ckpt runs/evidence_tum_pairs-seed0/checkpoints/last.ckpt \
        --dataset tum --root data/synthetic/tum-handheld-44x300-64x192-seed10-tl0 --frame-step 3 \
        --sequences rgbd_dataset_synth_00 rgbd_dataset_synth_01

Frames are read at every `--frame-step`-th frame, as the run trained (`data.init_args.frame_step`), at the
run's training size, and predicted with windows of `--seq-len` (default 2: Tracking's frame pairs).

`--baseline` instead of `--ckpt` scores `dvo baseline` (FAST + essential matrix, each step's length from the
truth) on the same frames at `--size` (default: native), over the steps it measured: its directions say how
much of the translation's direction two frames of that size show a classic method.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from dvo.baseline import Status, run_baseline
from dvo.cli.arguments import parse_size
from dvo.core.poses import relative_poses, rotation_angle, rotation_vector
from dvo.core.stats import pearson
from dvo.data.datamodules import every
from dvo.data.select import read
from dvo.data.sequence import SequenceReader
from dvo.inference import load_run, predict_reader, trained_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--ckpt", type=Path)
    source.add_argument("--baseline", action="store_true", help="score `dvo baseline` instead of a network")
    parser.add_argument("--size", type=parse_size, help="HxW the baseline tracks at (default: native)")
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--root", type=Path, required=True)
    parser.add_argument("--sequences", nargs="+", required=True)
    parser.add_argument("--frame-step", type=int, default=1)
    parser.add_argument("--seq-len", type=int, default=2)
    args = parser.parse_args()
    module, config = (None, None) if args.baseline else load_run(args.ckpt)
    size = None if config is None else trained_size(config)
    est, gt = [], []
    for name in args.sequences:
        sequence = every(read(args.dataset, args.root, name, "image_2"), args.frame_step)
        if sequence.poses is None:
            parser.error(f"sequence {name} under {args.root} has no ground-truth poses to compare with")
        if module is None:
            result = run_baseline(sequence, args.size)
            measured = np.array([status is Status.OK for status in result.status[1:]])
            est.append(relative_poses(result.poses)[measured])
            gt.append(relative_poses(sequence.poses)[measured])
        else:
            reader = SequenceReader(sequence, size)
            est.append(relative_poses(predict_reader(module, reader, seq_len=args.seq_len).trajectory.poses.numpy()))
            gt.append(relative_poses(sequence.poses))
    e, g = np.concatenate(est), np.concatenate(gt)
    print(f"{len(e)} steps")
    speed_e, speed_g = np.linalg.norm(e[:, :3, 3], axis=1), np.linalg.norm(g[:, :3, 3], axis=1)
    rotation = rotation_angle(g[:, :3, :3])
    edges = np.quantile(rotation, [0, 1 / 3, 2 / 3, 1])
    for lo, hi in itertools.pairwise(edges):
        m = (rotation >= lo) & (rotation <= hi)
        ratio = speed_e[m].mean() / speed_g[m].mean()
        print(f"true rotation {np.degrees(lo):.2f}-{np.degrees(hi):.2f} deg ({m.sum()} steps): speed corr "
              f"{pearson(speed_e[m], speed_g[m]):.3f}, mean estimated / true {ratio:.2f}")
    for axis, label in enumerate("xyz"):
        print(f"t{label} (camera frame): corr {pearson(e[:, axis, 3], g[:, axis, 3]):.3f}, std true "
              f"{g[:, axis, 3].std():.4f} m, estimated {e[:, axis, 3].std():.4f} m")
    # The direction alone (unit vectors), which the baseline measures and takes no length for.
    unit_e = e[:, :3, 3] / np.maximum(speed_e, 1e-12)[:, None]
    unit_g = g[:, :3, 3] / np.maximum(speed_g, 1e-12)[:, None]
    angle = np.degrees(np.arccos(np.clip((unit_e * unit_g).sum(1), -1.0, 1.0)))
    axes = ", ".join(f"t{label} {pearson(unit_e[:, axis], unit_g[:, axis]):.3f}" for axis, label in enumerate("xyz"))
    print(f"direction: median angle error {np.median(angle):.1f} deg; unit-vector corr {axes}")
    # A sideways step tx moves the image as a turn about the vertical axis y does, a vertical step ty as one
    # about x: where the network cannot tell them apart by parallax, its error follows the true turn.
    turn = rotation_vector(g[:, :3, :3])
    for axis, label, about in ((0, "x", 1), (1, "y", 0)):
        error = e[:, axis, 3] - g[:, axis, 3]
        print(f"t{label} error: corr with the true rotation about {'xyz'[about]} "
              f"{pearson(error, turn[:, about]):.3f}, with the true t{label} {pearson(error, g[:, axis, 3]):.3f}")


if __name__ == "__main__":
    main()
