"""KITTI odometry: `ROOT/sequences/NN/image_{0,1,2,3}/NNNNNN.png`, `times.txt`, `calib.txt`, `ROOT/poses/NN.txt`.

`calib.txt` comes with labelled rows (`P0: ...` .. `P3:`, `Tr:`) or as bare rows in the order P0, P1, P2, P3
(some copies lost the labels). The intrinsics of camera `image_k` are the left 3x3 block of `Pk`. The
ground-truth poses are those of camera 0 (KITTI publishes no others); monocular VO on `image_2` uses
them unchanged, as the paper and common practice do. Sequences 11-21 have no poses: they load with
`poses=None` for prediction. A sequence without `times.txt` (some copies omit it) loads with a warning:
its frames are the `NNNNNN.png` files, numbered from 0 without gaps, at KITTI's 10 Hz.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from dvo.data.images import image_size
from dvo.data.sequence import Sequence
from dvo.errors import DataError, FormatError
from dvo.trajectory import read_kitti

DATASET = "kitti"  # `Sequence.dataset` of its sequences: the name of its profile, `dvo.datasets.KITTI`
KITTI_TRAIN = ["00", "02", "08", "09"]  # the paper's training split
KITTI_TEST = ["03", "04", "05", "06", "07", "10"]  # the paper's test split
CAMERAS = ("image_0", "image_1", "image_2", "image_3")
PROJECTION_VALUES = 12  # a 3x4 row-major matrix per calib row
FRAME_DIGITS = 6
FRAME_RATE = 10.0  # Hz, KITTI's camera rate: the timestamps of a sequence without times.txt


def read_times(path: Path) -> np.ndarray:
    """(N,) float64 seconds, one per line of `times.txt`."""
    if not path.is_file():
        raise DataError(f"{path}: times file is missing")
    values = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        try:
            value = float(line)
        except ValueError:
            raise FormatError(path, f"expected one timestamp, got {line.strip()!r}", number) from None
        if not np.isfinite(value):
            raise FormatError(path, f"timestamp is not finite: {line.strip()!r}", number)
        values.append(value)
    return np.array(values, dtype=np.float64)


def read_calib(path: Path) -> dict[str, np.ndarray]:
    """Rows of `calib.txt` as (3, 4) arrays keyed `P0`.. (and `Tr`), labelled or not."""
    if not path.is_file():
        raise DataError(f"{path}: calibration file is missing")
    rows: dict[str, np.ndarray] = {}
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        label, _, rest = line.partition(":")
        if not rest:
            label, rest = f"P{len(rows)}", line
        try:
            values = np.array(rest.split(), dtype=np.float64)
        except ValueError:
            raise FormatError(path, f"row {label.strip()} holds a non-number", number) from None
        if values.size != PROJECTION_VALUES or not np.isfinite(values).all():
            raise FormatError(path, f"row {label.strip()} needs {PROJECTION_VALUES} finite numbers, "
                                    f"got {values.size}", number)
        rows[label.strip()] = values.reshape(3, 4)
    return rows


def camera_intrinsics(path: Path, camera: str) -> np.ndarray:
    """(3, 3) intrinsics of `camera` (`image_k`) from `calib.txt`."""
    if camera not in CAMERAS:
        raise DataError(f"unknown KITTI camera {camera!r}, expected one of {', '.join(CAMERAS)}")
    key = f"P{camera[-1]}"
    rows = read_calib(path)
    if key not in rows:
        raise FormatError(path, f"no {key} row for camera {camera} (rows: {', '.join(rows) or 'none'})")
    return rows[key][:, :3].copy()


def read_sequence(root: str | Path, name: str, camera: str = "image_2") -> Sequence:
    """Load sequence `name` of the KITTI odometry tree at `root` (frames are listed, not decoded).

    Every frame `000000.png`..that `times.txt` announces must exist, no other frame may, and the poses
    (when `poses/NN.txt` exists) must count as many as the frames.
    """
    root = Path(root)
    folder = root / "sequences" / name
    if not folder.is_dir():
        raise DataError(f"{folder}: KITTI sequence {name} is missing{layout_hint(root)}")
    image_dir = folder / camera
    if not image_dir.is_dir():
        present = [c for c in CAMERAS if (folder / c).is_dir()]
        raise DataError(f"{image_dir}: sequence {name} has no camera folder {camera}; it has "
                        f"{', '.join(present) or 'none of ' + ', '.join(CAMERAS)} (choose one with --camera, or "
                        "the data option camera)")
    if (folder / "times.txt").is_file():
        timestamps = read_times(folder / "times.txt")
    else:
        count = len(list(image_dir.glob("*.png")))
        warnings.warn(f"{folder / 'times.txt'} is missing: timestamps of {count} frames at {FRAME_RATE:g} Hz",
                      stacklevel=2)
        timestamps = np.arange(count) / FRAME_RATE
    frames = [image_dir / f"{i:0{FRAME_DIGITS}d}.png" for i in range(len(timestamps))]
    for index, frame in enumerate(frames):
        if not frame.is_file():
            raise DataError(f"{frame}: image file is missing (frame {index} of sequence {name}, "
                            f"{len(frames)} frames expected)")
    extra = sorted(set(image_dir.glob("*.png")) - set(frames))
    if extra:
        raise DataError(f"{extra[0]}: {len(extra)} frame file(s) beyond the {len(frames)} of times.txt")
    if not frames:
        raise DataError(f"{folder / 'times.txt'}: sequence {name} has no frames")
    intrinsics = camera_intrinsics(folder / "calib.txt", camera)
    pose_file = root / "poses" / f"{name}.txt"
    poses = None
    if pose_file.is_file():
        poses = read_kitti(pose_file).poses.numpy()
        if len(poses) != len(frames):
            raise DataError(f"{pose_file}: {len(poses)} poses for the {len(frames)} frames of sequence {name} "
                            f"({image_dir})")
    return Sequence(name, DATASET, frames, timestamps, poses, intrinsics, image_size(frames[0]))


def layout_hint(root: Path) -> str:
    """What to pass instead when the KITTI root `root` has no `sequences/` folder (one level off, say); empty
    when it has one."""
    if (root / "sequences").is_dir():
        return ""
    near = [root.parent] if (root.parent / "sequences").is_dir() else sorted(
        p.parent for p in root.glob("*/sequences") if p.is_dir())
    guess = f" ({near[0]}?)" if near else ""
    return f"; {root} has no sequences/ folder: pass the folder that holds sequences/ and poses/{guess}"


def list_sequences(root: str | Path) -> list[str]:
    """Names of the sequences under `root/sequences`, sorted."""
    folder = Path(root) / "sequences"
    if not folder.is_dir():
        raise DataError(f"{folder}: no KITTI sequences folder{layout_hint(Path(root))}")
    return sorted(p.name for p in folder.iterdir() if p.is_dir())
