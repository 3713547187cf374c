"""Writers of a synthetic sequence in the on-disk layouts of KITTI odometry and TUM RGB-D.

`dvo.datasets`' synthetic layouts call them (imported when first used); `dvo.render.jobs.generate` names
the sequences and their TUM epochs through those layouts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from dvo.data.images import write_rgb
from dvo.render.sequence import SyntheticSequence
from dvo.trajectory import Trajectory, write_kitti, write_tum

STEREO_BASELINE = 0.54  # m, KITTI's, for the P1 / P3 rows of calib.txt
TUM_EPOCH = 1_600_000_000.0  # s, first timestamp of synthetic TUM sequences (TUM stamps are Unix times)
TUM_SEQUENCE_GAP = 10_000.0  # s between the epochs of consecutive synthetic TUM sequences
STAMP_DECIMALS = 6  # as TUM's file names


def _calib_rows(K: np.ndarray) -> str:
    """KITTI `calib.txt` text: P0..P3 (P1, P3 shifted by the stereo baseline) and Tr, labelled."""
    left = np.hstack([K, np.zeros((3, 1))])
    right = left.copy()
    right[0, 3] = -K[0, 0] * STEREO_BASELINE
    rows = {"P0": left, "P1": right, "P2": left, "P3": right, "Tr": np.eye(4)[:3]}
    return "".join(f"{label}: {' '.join(f'{v:.12e}' for v in m.reshape(-1))}\n" for label, m in rows.items())


def write_kitti_sequence(root: Path, name: str, sequence: SyntheticSequence) -> Path:
    """Write `root/sequences/<name>/{image_2/NNNNNN.png, times.txt, calib.txt}` and `root/poses/<name>.txt`."""
    folder = root / "sequences" / name
    for index, frame in enumerate(sequence.frames()):
        write_rgb(folder / "image_2" / f"{index:06d}.png", frame)
    (folder / "times.txt").write_text("".join(f"{t:.6e}\n" for t in sequence.timestamps))
    (folder / "calib.txt").write_text(_calib_rows(sequence.intrinsics))
    (root / "poses").mkdir(parents=True, exist_ok=True)
    write_kitti(root / "poses" / f"{name}.txt", Trajectory(torch.from_numpy(sequence.poses)))
    return folder


def write_tum_sequence(root: Path, name: str, sequence: SyntheticSequence, epoch: float) -> Path:
    """Write `root/rgbd_dataset_synth_<name>/{rgb.txt, rgb/<stamp>.png, groundtruth.txt, calibration.txt}`."""
    folder = root / f"rgbd_dataset_synth_{name}"
    stamps = np.round(epoch + sequence.timestamps, STAMP_DECIMALS)
    lines = ["# color images", f"# file: 'rgbd_dataset_synth_{name}' (dvo synth)", "# timestamp filename"]
    for stamp, frame in zip(stamps, sequence.frames(), strict=True):
        file = f"rgb/{stamp:.{STAMP_DECIMALS}f}.png"
        write_rgb(folder / file, frame)
        lines.append(f"{stamp:.{STAMP_DECIMALS}f} {file}")
    (folder / "rgb.txt").write_text("\n".join(lines) + "\n")
    write_tum(folder / "groundtruth.txt", Trajectory(torch.from_numpy(sequence.poses), torch.from_numpy(stamps)))
    K = sequence.intrinsics
    (folder / "calibration.txt").write_text(f"{K[0, 0]:.9g} {K[1, 1]:.9g} {K[0, 2]:.9g} {K[1, 2]:.9g}\n")
    return folder
