"""Which translation axes a trained network reads: per-axis correlation of its frame-to-frame translation with
the truth's, the speed correlation in thirds of the true rotation, and how much of each sideways / vertical
translation error follows the turn that moves the image alike (docs/results.md, "TUM layout").

    .venv/bin/python scripts/translation_axes.py --ckpt runs/evidence_tum_pairs-seed0/checkpoints/last.ckpt \
        --dataset tum --root data/synthetic/tum-handheld-44x300-64x192-seed10-tl0 --frame-step 3 \
        --sequences rgbd_dataset_synth_00 rgbd_dataset_synth_01

Frames are read at every `--frame-step`-th frame, as the run trained (`data.init_args.frame_step`), at the
run's training size, and predicted with windows of `--seq-len` (default 2: Tracking's frame pairs).
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from dvo.core.poses import relative_poses, rotation_angle, rotation_vector
from dvo.core.stats import pearson
from dvo.data.datamodules import every
from dvo.data.select import read
from dvo.data.sequence import SequenceReader
from dvo.inference import load_module, predict_reader, run_config, trained_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ckpt", type=Path, required=True)
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--root", type=Path, required=True)
    parser.add_argument("--sequences", nargs="+", required=True)
    parser.add_argument("--frame-step", type=int, default=1)
    parser.add_argument("--seq-len", type=int, default=2)
    args = parser.parse_args()
    module = load_module(args.ckpt)
    size = trained_size(run_config(args.ckpt))
    est, gt = [], []
    for name in args.sequences:
        sequence = every(read(args.dataset, args.root, name, "image_2"), args.frame_step)
        prediction = predict_reader(module, SequenceReader(sequence, size), seq_len=args.seq_len)
        est.append(relative_poses(prediction.trajectory.poses.numpy()))
        gt.append(relative_poses(sequence.poses))
    e, g = np.concatenate(est), np.concatenate(gt)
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
    # A sideways step tx moves the image as a turn about the vertical axis y does, a vertical step ty as one
    # about x: where the network cannot tell them apart by parallax, its error follows the true turn.
    turn = rotation_vector(g[:, :3, :3])
    for axis, label, about in ((0, "x", 1), (1, "y", 0)):
        error = e[:, axis, 3] - g[:, axis, 3]
        print(f"t{label} error: corr with the true rotation about {'xyz'[about]} "
              f"{pearson(error, turn[:, about]):.3f}, with the true t{label} {pearson(error, g[:, axis, 3]):.3f}")


if __name__ == "__main__":
    main()
