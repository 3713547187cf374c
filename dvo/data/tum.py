"""TUM RGB-D: `rgbd_dataset_*/rgb.txt`, `rgb/<stamp>.png`, `groundtruth.txt` (x y z w quaternions).

Frames are matched to the ground truth as the TUM tools do (`dvo.trajectory.associate`, |dt| < 0.02 s,
greedy by |dt|). A frame without ground truth within the tolerance is reported: `missing_gt="error"`
raises, `"drop"` removes it with a warning that names the file, the count and the first frames.

Intrinsics: a sequence folder may hold `calibration.txt` (one line `fx fy cx cy`, as the synthetic
generator writes); otherwise the Freiburg camera named in the folder (`freiburg1`..`3`) gives the TUM
page's published values (lens distortion is ignored, as in the paper).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import torch

from dvo.data.images import image_size
from dvo.data.sequence import Sequence
from dvo.errors import DataError, FormatError
from dvo.trajectory import MAX_DT, associate, read_tum

# The paper's 10 test sequences (Table 5). The paper's table says fr2/large_cabinet; TUM publishes it as
# freiburg3_large_cabinet (1011 frames, as the table counts).
DATASET = "tum"  # `Sequence.dataset` of its sequences: the name of its profile, `dvo.datasets.TUM`
TUM_TEST = [
    "rgbd_dataset_freiburg2_desk",
    "rgbd_dataset_freiburg2_360_kidnap",
    "rgbd_dataset_freiburg2_pioneer_360",
    "rgbd_dataset_freiburg2_pioneer_slam3",
    "rgbd_dataset_freiburg3_large_cabinet",
    "rgbd_dataset_freiburg3_sitting_static",
    "rgbd_dataset_freiburg3_nostructure_notexture_near_withloop",
    "rgbd_dataset_freiburg3_nostructure_texture_near_withloop",
    "rgbd_dataset_freiburg3_structure_notexture_far",
    "rgbd_dataset_freiburg3_structure_texture_far",
]
# The paper trains on 19 unpublished TUM sequences. This default takes 19 other public sequences with
# ground truth, covering the same cameras and motion kinds (hand-held, robot, texture/structure cases).
TUM_TRAIN = [
    "rgbd_dataset_freiburg1_xyz",
    "rgbd_dataset_freiburg1_rpy",
    "rgbd_dataset_freiburg1_desk",
    "rgbd_dataset_freiburg1_desk2",
    "rgbd_dataset_freiburg1_room",
    "rgbd_dataset_freiburg1_360",
    "rgbd_dataset_freiburg1_floor",
    "rgbd_dataset_freiburg1_plant",
    "rgbd_dataset_freiburg1_teddy",
    "rgbd_dataset_freiburg2_xyz",
    "rgbd_dataset_freiburg2_rpy",
    "rgbd_dataset_freiburg2_360_hemisphere",
    "rgbd_dataset_freiburg2_pioneer_slam",
    "rgbd_dataset_freiburg2_pioneer_slam2",
    "rgbd_dataset_freiburg2_desk_with_person",
    "rgbd_dataset_freiburg3_long_office_household",
    "rgbd_dataset_freiburg3_nostructure_texture_far",
    "rgbd_dataset_freiburg3_structure_notexture_near",
    "rgbd_dataset_freiburg3_structure_texture_near",
]
FREIBURG_INTRINSICS = {  # fx fy cx cy at 640x480, from the TUM RGB-D page
    "freiburg1": (517.3, 516.5, 318.6, 255.3),
    "freiburg2": (520.9, 521.0, 325.1, 249.7),
    "freiburg3": (535.4, 539.2, 320.1, 247.6),
}
CALIBRATION_FILE = "calibration.txt"
MISSING_GT_POLICIES = ("error", "drop")
_SHOWN = 5  # frames named in a report


def read_frame_list(path: Path) -> tuple[np.ndarray, list[Path]]:
    """`rgb.txt` -> (N,) float64 stamps and the N image paths (relative to the file's folder)."""
    if not path.is_file():
        raise DataError(f"{path}: frame list is missing")
    stamps: list[float] = []
    frames: list[Path] = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        try:
            stamp = float(fields[0])
        except ValueError:
            raise FormatError(path, f"expected 'timestamp filename', got {line.strip()!r}", number) from None
        if len(fields) != 2 or not np.isfinite(stamp):
            raise FormatError(path, f"expected 'timestamp filename', got {line.strip()!r}", number)
        if stamps and stamp <= stamps[-1]:
            raise FormatError(path, f"timestamp {fields[0]} does not increase", number)
        stamps.append(stamp)
        frames.append(path.parent / fields[1])
    return np.array(stamps, dtype=np.float64), frames


def read_intrinsics(folder: Path) -> np.ndarray:
    """(3, 3) intrinsics at the native size: `calibration.txt`, else the Freiburg camera of the name."""
    calib = folder / CALIBRATION_FILE
    if calib.is_file():
        try:
            fx, fy, cx, cy = (float(v) for v in calib.read_text().split())
        except ValueError:
            raise FormatError(calib, "expected one line 'fx fy cx cy'", 1) from None
    else:
        match = re.search(r"freiburg[123]", folder.name)
        if match is None:
            raise DataError(f"{folder}: no {CALIBRATION_FILE} and no freiburg1/2/3 camera in the name")
        fx, fy, cx, cy = FREIBURG_INTRINSICS[match.group()]
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def read_sequence(folder: str | Path, missing_gt: str = "drop", max_dt: float = MAX_DT) -> Sequence:
    """Load one TUM sequence folder, frames associated to `groundtruth.txt` (frames not decoded).

    Args:
        folder: the `rgbd_dataset_*` folder.
        missing_gt: "error" or "drop" (with a warning) for frames without ground truth within `max_dt`.
        max_dt: association tolerance in seconds.
    """
    folder = Path(folder)
    if missing_gt not in MISSING_GT_POLICIES:
        raise DataError(f"missing_gt must be one of {MISSING_GT_POLICIES}, got {missing_gt!r}")
    if not folder.is_dir():
        raise DataError(f"{folder}: TUM sequence is missing")
    frame_list = folder / "rgb.txt"
    stamps, frames = read_frame_list(frame_list)
    if not frames:
        raise DataError(f"{frame_list}: sequence {folder.name} has no frames")
    for index, frame in enumerate(frames):
        if not frame.is_file():
            raise DataError(f"{frame}: image file is missing (frame {index} of {frame_list})")
    gt_file = folder / "groundtruth.txt"
    if not gt_file.is_file():
        raise DataError(f"{gt_file}: ground truth is missing")
    gt = read_tum(gt_file)
    assert gt.timestamps is not None  # a TUM file always has them
    index_gt, index_frame = associate(gt.timestamps, torch.from_numpy(stamps), max_dt)
    matched = np.zeros(len(frames), dtype=bool)
    matched[index_frame.numpy()] = True
    unmatched = np.flatnonzero(~matched)
    if len(unmatched):
        shown = ", ".join(f"{i} ({frames[i].name})" for i in unmatched[:_SHOWN])
        message = (f"{frame_list}: {len(unmatched)} of {len(frames)} frames have no ground truth in {gt_file.name}"
                   f" within {max_dt} s: frames {shown}{' ...' if len(unmatched) > _SHOWN else ''}")
        if missing_gt == "error" or len(unmatched) == len(frames):
            raise DataError(message + ("" if len(unmatched) < len(frames) else ": none is left (are the two files "
                                       "of the same recording, both in seconds?)"))
        warnings.warn(message + "; they are dropped", stacklevel=2)
    poses = np.empty((len(frames), 4, 4))
    poses[index_frame.numpy()] = gt.poses[index_gt].numpy()
    keep = np.flatnonzero(matched)
    frames = [frames[i] for i in keep]
    return Sequence(folder.name, DATASET, frames, stamps[keep], poses[keep], read_intrinsics(folder),
                    image_size(frames[0]))


def list_sequences(root: str | Path) -> list[str]:
    """Names of the `rgbd_dataset_*` folders under `root`, sorted."""
    root = Path(root)
    if not root.is_dir():
        raise DataError(f"{root}: TUM root folder is missing")
    return sorted(p.name for p in root.iterdir() if p.is_dir() and p.name.startswith("rgbd_dataset_"))
