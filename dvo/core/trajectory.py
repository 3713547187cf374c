"""Trajectory files (KITTI odometry poses, TUM RGB-D trajectories), read into numpy arrays.

* KITTI: one pose per line, 12 numbers, the top 3x4 rows of the camera-to-world matrix `T_w_c`,
  row-major; line i is frame i (no timestamp).
* TUM: `timestamp tx ty tz qx qy qz qw` (quaternion x y z w); `#` starts a comment (a whole line, or the
  end of one, as numpy and evo read these files); as the TUM tools, commas are accepted as separators and
  the quaternion is normalised.

Malformed files raise `dvo.errors.FormatError` naming the file and line; nothing is skipped silently.
`dvo.trajectory` gives the same trajectories as torch tensors and writes trajectory files.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Generic, TypeVar

import numpy as np

from dvo.core.poses import make_pose, orthonormality_error, quat_to_rotmat
from dvo.errors import DataError, FormatError

if TYPE_CHECKING:
    import torch

# The array type of a trajectory: numpy here, torch tensors in `dvo.trajectory` (a forward reference: no torch import)
Array = TypeVar("Array", np.ndarray, "torch.Tensor")

KITTI_COLUMNS = 12
TUM_COLUMNS = 8
ROTATION_TOLERANCE = 1e-2  # largest |R^T R - I| entry, |det R - 1| or |‖q‖ - 1| accepted in a file


@dataclass
class Trajectory(Generic[Array]):
    """Poses of one sequence, as numpy arrays (`dvo.core` readers) or torch tensors (`dvo.trajectory`).

    Attributes:
        poses: (N, 4, 4) float64 camera-to-world matrices `T_w_c`.
        timestamps: (N,) float64 seconds, strictly increasing, or None (KITTI files have none).
    """

    poses: Array
    timestamps: Array | None = None

    def __post_init__(self) -> None:
        if self.poses.ndim != 3 or tuple(self.poses.shape[-2:]) != (4, 4):
            raise ValueError(f"poses must have shape (N, 4, 4), got {tuple(self.poses.shape)}")
        if self.timestamps is not None and tuple(self.timestamps.shape) != tuple(self.poses.shape[:1]):
            raise ValueError(f"timestamps must have shape ({len(self.poses)},), got {tuple(self.timestamps.shape)}")

    def __len__(self) -> int:
        return self.poses.shape[0]

    @property
    def positions(self) -> Array:
        """(N, 3) camera centres in the world frame."""
        return self.poses[:, :3, 3]

    def as_numpy(self) -> Trajectory[np.ndarray]:
        """The same trajectory as float64 numpy arrays (CPU tensors are converted)."""
        stamps = None if self.timestamps is None else np.asarray(self.timestamps, dtype=np.float64)
        return Trajectory(np.asarray(self.poses, dtype=np.float64), stamps)


def _read_text(path: Path) -> str:
    """The file's text; a file that is not UTF-8 text (UTF-16, binary) is a FormatError."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise DataError(f"{path}: cannot read the file ({err.strerror or err})") from err
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        byte = data[err.start]
        raise FormatError(path, f"not a text trajectory file (byte 0x{byte:02x} at offset {err.start} is not "
                                "UTF-8: UTF-16 or binary?)") from None
    if "\0" in text:
        raise FormatError(path, f"not a text trajectory file (NUL byte at offset {text.index(chr(0))}: "
                                "UTF-16 or binary?)")
    return text


def _fields(line: str, comments: bool) -> list[str]:
    """The fields of a line: whitespace-separated, and with `comments` also comma-separated, up to a `#`."""
    return line.split("#", 1)[0].replace(",", " ").split() if comments else line.split()


def _is_data(line: str, comments: bool) -> bool:
    """Whether a line holds fields (is neither blank nor, with `comments`, only a comment)."""
    return bool((line.split("#", 1)[0].replace(",", " ") if comments else line).strip())


@dataclass
class _Rows:
    """The numbers of a file's data lines, (M, columns) float64, and the text they were read from."""

    path: Path
    text: str
    comments: bool
    values: np.ndarray

    def check(self, ok: np.ndarray | np.bool_, message: str, rows: np.ndarray | None = None) -> None:
        """Raise a FormatError at the line of the first False in `ok`, of the data rows `rows` (default all)."""
        if ok.all():
            return
        row = int(np.argmin(ok)) if rows is None else int(rows[np.argmin(ok)])
        raise FormatError(self.path, message, self.line(row))

    def line(self, row: int) -> int:
        """1-based line number of data row `row`."""
        return [n for n, line in enumerate(self.text.splitlines(), start=1) if _is_data(line, self.comments)][row]


def _read_rows(path: Path, columns: int, comments: bool) -> _Rows:
    """The numbers of every data line. numpy's C parser reads a well-formed file (3x faster than Python);
    a file it refuses goes through `_read_lines`, which names the first bad line."""
    text = _read_text(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an empty file warns; let the line-by-line reader explain it
            data = io.StringIO(text.replace(",", " ") if comments else text)
            values = np.loadtxt(data, dtype=np.float64, comments="#" if comments else None, ndmin=2)
    except (ValueError, UserWarning):
        values = None
    if values is None or values.shape[1] != columns or not len(values):
        values = _read_lines(path, text, columns, comments)
    rows = _Rows(path, text, comments, values)
    rows.check(np.isfinite(values).all(axis=1), "non-finite value (nan or inf)")
    return rows


def _read_lines(path: Path, text: str, columns: int, comments: bool) -> np.ndarray:
    """`_read_rows` line by line: (M, columns) float64, or a FormatError naming the first bad line."""
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = _fields(line, comments)
        if not fields:
            continue
        if len(fields) != columns:
            raise FormatError(path, f"expected {columns} numbers, found {len(fields)}", number)
        try:
            rows.append([float(field) for field in fields])
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise FormatError(path, f"not a number: {bad!r}", number) from None
    if not rows:
        raise FormatError(path, "no poses in the file (empty or only comments)")
    return np.asarray(rows, dtype=np.float64)


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


def read_kitti(path: str | Path) -> Trajectory[np.ndarray]:
    """Read a KITTI odometry pose file (12 numbers per line, 3x4 row-major `T_w_c`) into numpy arrays.

    The rotation blocks are kept as stored (the devkit evaluates the raw matrices); one that is
    not a rotation within `ROTATION_TOLERANCE` is an error.
    """
    path = Path(path)
    rows = _read_rows(path, KITTI_COLUMNS, comments=False)
    top = rows.values.reshape(-1, 3, 4)
    error = orthonormality_error(top[:, :, :3])
    rows.check(error < ROTATION_TOLERANCE, f"rotation is not orthonormal (tolerance {ROTATION_TOLERANCE})")
    return Trajectory(make_pose(top[:, :, :3], top[:, :, 3]))


def read_tum(path: str | Path) -> Trajectory[np.ndarray]:
    """Read a TUM trajectory file (`timestamp tx ty tz qx qy qz qw`, `#` comments) into numpy arrays.

    Timestamps must not decrease; of lines with the same timestamp the last is kept (with a warning),
    since the TUM tools keep the last. Quaternions must have unit norm within `ROTATION_TOLERANCE`
    and are normalised (as `evaluate_rpe.py` does).
    """
    path = Path(path)
    rows = _read_rows(path, TUM_COLUMNS, comments=True)
    stamps = rows.values[:, 0]
    rows.check(np.concatenate([[True], stamps[1:] >= stamps[:-1]]), "timestamp decreases")
    # A repeated stamp: the TUM tools read files into a dict, so the later line wins. Do the same, loudly.
    last = np.concatenate([stamps[1:] > stamps[:-1], [True]])
    if not last.all():
        warnings.warn(
            f"{path}:{rows.line(int(np.argmin(last)))}: {int((~last).sum())} repeated timestamp(s); the later "
            "line is used, as the TUM tools do",
            stacklevel=2,
        )
    kept = np.flatnonzero(last)
    table = rows.values[kept]
    q = table[:, 4:8]
    unit = np.abs(np.sqrt(np.sum(q * q, axis=-1)) - 1) < ROTATION_TOLERANCE
    rows.check(unit, f"quaternion does not have unit norm (tolerance {ROTATION_TOLERANCE})", kept)
    return Trajectory(make_pose(quat_to_rotmat(q), table[:, 1:4]), table[:, 0].copy())
