"""Trajectory files (KITTI odometry poses, TUM RGB-D trajectories) and TUM timestamp association.

* KITTI: one pose per line, 12 numbers, the top 3x4 rows of the camera-to-world matrix `T_w_c`,
  row-major; line i is frame i (no timestamp).
* TUM: `timestamp tx ty tz qx qy qz qw` (quaternion x y z w), `#` comment lines; as the TUM tools,
  commas are accepted as separators and the quaternion is normalised.

Malformed files raise `dvo.errors.FormatError` naming the file and line; nothing is skipped silently.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from dvo import geometry
from dvo.errors import DataError, FormatError

KITTI_COLUMNS = 12
TUM_COLUMNS = 8
MAX_DT = 0.02  # s, the TUM tools' default association tolerance
ROTATION_TOLERANCE = 1e-2  # largest |R^T R - I| entry, |det R - 1| or |‖q‖ - 1| accepted in a file
_FLOAT_FORMAT = "%.17g"  # shortest format that round-trips every float64


@dataclass
class Trajectory:
    """Poses of one sequence.

    Attributes:
        poses: (N, 4, 4) float64 camera-to-world matrices `T_w_c`.
        timestamps: (N,) float64 seconds, strictly increasing, or None (KITTI files have none).
    """

    poses: torch.Tensor
    timestamps: torch.Tensor | None = None

    def __post_init__(self) -> None:
        if self.poses.dim() != 3 or self.poses.shape[-2:] != (4, 4):
            raise ValueError(f"poses must have shape (N, 4, 4), got {tuple(self.poses.shape)}")
        if self.timestamps is not None and self.timestamps.shape != self.poses.shape[:1]:
            raise ValueError(f"timestamps must have shape ({len(self.poses)},), got {tuple(self.timestamps.shape)}")

    def __len__(self) -> int:
        return self.poses.shape[0]

    @property
    def positions(self) -> torch.Tensor:
        """(N, 3) camera centres in the world frame."""
        return self.poses[:, :3, 3]

    def select(self, index: torch.Tensor) -> Trajectory:
        """The poses (and timestamps) at `index` (a (M,) long tensor or boolean mask)."""
        stamps = None if self.timestamps is None else self.timestamps[index]
        return Trajectory(self.poses[index], stamps)


def _read_rows(path: Path, columns: int, comments: bool) -> tuple[np.ndarray, np.ndarray]:
    """Numbers of every data line, (M, columns) float64, and their 1-based line numbers (M,)."""
    try:
        text = path.read_text()
    except OSError as err:
        raise DataError(f"{path}: cannot read the file ({err.strerror or err})") from err
    rows, numbers = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.replace(",", " ").split() if comments else line.split()
        if not fields or (comments and fields[0].startswith("#")):
            continue
        if len(fields) != columns:
            raise FormatError(path, f"expected {columns} numbers, found {len(fields)}", number)
        try:
            rows.append([float(field) for field in fields])
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise FormatError(path, f"not a number: {bad!r}", number) from None
        numbers.append(number)
    if not rows:
        raise FormatError(path, "no poses in the file (empty or only comments)")
    values, lines = np.asarray(rows, dtype=np.float64), np.asarray(numbers)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        raise FormatError(path, "non-finite value (nan or inf)", int(lines[np.argmin(finite)]))
    return values, lines


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


def _check(path: Path, ok: torch.Tensor, lines: np.ndarray, message: str) -> None:
    """Raise a FormatError at the first line where `ok` (M,) is False."""
    if not bool(ok.all()):
        raise FormatError(path, message, int(lines[int(torch.argmin(ok.to(torch.uint8)))]))


def read_kitti(path: str | Path) -> Trajectory:
    """Read a KITTI odometry pose file (12 numbers per line, 3x4 row-major `T_w_c`).

    The rotation blocks are kept as stored (the devkit evaluates the raw matrices); one that is
    not a rotation within `ROTATION_TOLERANCE` is an error.
    """
    path = Path(path)
    values, lines = _read_rows(path, KITTI_COLUMNS, comments=False)
    top = torch.from_numpy(values).reshape(-1, 3, 4)
    poses = geometry.make_pose(top[:, :, :3], top[:, :, 3])
    error = geometry.orthonormality_error(poses[:, :3, :3])
    _check(path, error < ROTATION_TOLERANCE, lines, f"rotation is not orthonormal (tolerance {ROTATION_TOLERANCE})")
    return Trajectory(poses)


def read_tum(path: str | Path) -> Trajectory:
    """Read a TUM trajectory file (`timestamp tx ty tz qx qy qz qw`, `#` comments).

    Timestamps must not decrease; of lines with the same timestamp the last is kept (with a warning),
    since the TUM tools keep the last. Quaternions must have unit norm within `ROTATION_TOLERANCE`
    and are normalised (as `evaluate_rpe.py` does).
    """
    path = Path(path)
    values, lines = _read_rows(path, TUM_COLUMNS, comments=True)
    table = torch.from_numpy(values)
    stamps = table[:, 0]
    ordered = torch.ones_like(stamps, dtype=torch.bool)
    ordered[1:] = stamps[1:] >= stamps[:-1]
    _check(path, ordered, lines, "timestamp decreases")
    # A repeated stamp: the TUM tools read files into a dict, so the later line wins. Do the same, loudly.
    last = torch.ones_like(ordered)
    last[:-1] = stamps[1:] > stamps[:-1]
    if not bool(last.all()):
        first = int(lines[int(torch.argmin(last.to(torch.uint8)))])
        warnings.warn(
            f"{path}:{first}: {int((~last).sum())} repeated timestamp(s); the later line is used, as the TUM tools do",
            stacklevel=2,
        )
        table, lines = table[last], lines[last.numpy()]
    stamps, t, q = table[:, 0], table[:, 1:4], table[:, 4:8]
    unit = (q.norm(dim=-1) - 1).abs() < ROTATION_TOLERANCE
    _check(path, unit, lines, f"quaternion does not have unit norm (tolerance {ROTATION_TOLERANCE})")
    poses = geometry.make_pose(geometry.quat_to_rotmat(q, order="xyzw"), t)
    return Trajectory(poses, stamps.clone())


def write_kitti(path: str | Path, trajectory: Trajectory) -> None:
    """Write the poses as a KITTI pose file (3x4 row-major per line)."""
    rows = trajectory.poses[:, :3, :].reshape(-1, KITTI_COLUMNS).double().numpy()
    np.savetxt(path, rows, fmt=_FLOAT_FORMAT)


def write_tum(path: str | Path, trajectory: Trajectory) -> None:
    """Write a TUM trajectory file (`timestamp tx ty tz qx qy qz qw`, one header comment)."""
    if trajectory.timestamps is None:
        raise ValueError("a TUM file needs timestamps")
    poses = trajectory.poses.double()
    q = geometry.rotmat_to_quat(poses[:, :3, :3], order="xyzw")
    rows = torch.cat([trajectory.timestamps.double()[:, None], poses[:, :3, 3], q], dim=-1).numpy()
    np.savetxt(path, rows, fmt=_FLOAT_FORMAT, header="timestamp tx ty tz qx qy qz qw")


def associate(
    stamps_a: torch.Tensor, stamps_b: torch.Tensor, max_dt: float = MAX_DT, offset: float = 0.0
) -> tuple[torch.Tensor, torch.Tensor]:
    """Match two lists of timestamps as the TUM tool `associate.py` does.

    The official tool sorts every pair `(|a - (b + offset)|, a, b)` with `|a - (b + offset)| < max_dt`
    and accepts pairs greedily, each stamp at most once. Here the candidate pairs come from a
    sorted merge (`searchsorted` windows), and the greedy pass runs in rounds: every pair that
    precedes, in that order, all other open pairs sharing one of its stamps (a locally dominant
    edge) belongs to the greedy matching (Preis 1999); those are accepted together, their stamps
    closed, and the rounds repeat. The result equals the official one, ties included.

    Args:
        stamps_a: (Na,) strictly increasing float64 seconds (the TUM tool's first list, ground truth).
        stamps_b: (Nb,) strictly increasing float64 seconds.
        max_dt: largest accepted |dt|, exclusive.
        offset: added to `stamps_b` before matching.

    Returns:
        Indices `(index_a, index_b)`, each (M,) long, sorted by `index_a`.
    """
    a, b = stamps_a.double(), stamps_b.double() + offset
    # Candidate windows, widened so rounding at the window edges cannot lose a pair; exact test below.
    lo = torch.searchsorted(b, a - 2 * max_dt)
    hi = torch.searchsorted(b, a + 2 * max_dt, right=True)
    counts = hi - lo
    index_a = torch.repeat_interleave(torch.arange(len(a)), counts)
    start = torch.cumsum(counts, 0) - counts
    index_b = lo[index_a] + torch.arange(len(index_a)) - start[index_a]
    dt = (a[index_a] - b[index_b]).abs()
    keep = dt < max_dt
    index_a, index_b, dt = index_a[keep], index_b[keep], dt[keep]
    # Pairs are generated in (a, b) order, so a stable sort by |dt| gives the tool's (|dt|, a, b) order.
    rank = torch.empty_like(index_a)
    rank[torch.sort(dt, stable=True).indices] = torch.arange(len(dt))
    open_a = torch.ones(len(a), dtype=torch.bool)
    open_b = torch.ones(len(b), dtype=torch.bool)
    matched = torch.zeros(len(dt), dtype=torch.bool)
    alive = torch.ones(len(dt), dtype=torch.bool)
    while bool(alive.any()):
        ia, ib, r = index_a[alive], index_b[alive], rank[alive]
        best_a = torch.full((len(a),), len(dt)).scatter_reduce(0, ia, r, "amin")
        best_b = torch.full((len(b),), len(dt)).scatter_reduce(0, ib, r, "amin")
        dominant = (best_a[ia] == r) & (best_b[ib] == r)
        open_a[ia[dominant]] = False
        open_b[ib[dominant]] = False
        matched[torch.nonzero(alive).squeeze(1)[dominant]] = True
        alive &= open_a[index_a] & open_b[index_b]
    return index_a[matched], index_b[matched]
