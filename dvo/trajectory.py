"""Trajectory files as torch tensors: the readers of `dvo.core.trajectory`, the writers, TUM association,
and the choice of a file format per dataset (`file_format`, `write_trajectory`).

`read_kitti` / `read_tum` return the `Trajectory` of the numpy readers in `dvo.core.trajectory` (the one
implementation of the formats, which `dvo evaluate` uses without torch) with float64 tensors;
`write_kitti` / `write_tum` write files those readers read back exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from dvo import geometry
from dvo.atomic import open_atomic
from dvo.core import association
from dvo.core import trajectory as files
from dvo.core.association import MAX_DT
from dvo.core.trajectory import KITTI_COLUMNS, Trajectory
from dvo.datasets import TRAJECTORY_FORMATS, profile
from dvo.errors import ConfigError

__all__ = ["FORMATS", "MAX_DT", "Trajectory", "associate", "check_format", "file_format", "read_kitti", "read_tum",
           "write_kitti", "write_trajectory", "write_tum"]

_FLOAT_FORMAT = "%.17g"  # shortest format that round-trips every float64


def _as_torch(trajectory: Trajectory[np.ndarray]) -> Trajectory[torch.Tensor]:
    stamps = None if trajectory.timestamps is None else torch.from_numpy(trajectory.timestamps)
    return Trajectory(torch.from_numpy(trajectory.poses), stamps)


def read_kitti(path: str | Path) -> Trajectory[torch.Tensor]:
    """`dvo.core.trajectory.read_kitti` with (N, 4, 4) float64 tensor poses."""
    return _as_torch(files.read_kitti(path))


def read_tum(path: str | Path) -> Trajectory[torch.Tensor]:
    """`dvo.core.trajectory.read_tum` with float64 tensors: (N, 4, 4) poses, (N,) timestamps."""
    return _as_torch(files.read_tum(path))


def write_kitti(path: str | Path, trajectory: Trajectory[torch.Tensor]) -> None:
    """Write the poses as a KITTI pose file (3x4 row-major per line), atomically (`dvo.atomic`)."""
    rows = trajectory.poses[:, :3, :].reshape(-1, KITTI_COLUMNS).double().numpy()
    with open_atomic(path) as f:
        np.savetxt(f, rows, fmt=_FLOAT_FORMAT)


def write_tum(path: str | Path, trajectory: Trajectory[torch.Tensor]) -> None:
    """Write a TUM trajectory file (`timestamp tx ty tz qx qy qz qw`, one header comment), atomically."""
    if trajectory.timestamps is None:
        raise ValueError("a TUM file needs timestamps")
    poses = trajectory.poses.double()
    q = geometry.rotmat_to_quat(poses[:, :3, :3], order="xyzw")
    rows = torch.cat([trajectory.timestamps.double()[:, None], poses[:, :3, 3], q], dim=-1).numpy()
    with open_atomic(path) as f:
        np.savetxt(f, rows, fmt=_FLOAT_FORMAT, header="timestamp tx ty tz qx qy qz qw")


def associate(
    stamps_a: torch.Tensor, stamps_b: torch.Tensor, max_dt: float = MAX_DT, offset: float = 0.0
) -> tuple[torch.Tensor, torch.Tensor]:
    """`dvo.core.association.associate` (the TUM tool's matching) of (Na,) and (Nb,) tensors of seconds.

    Returns:
        Indices `(index_a, index_b)`, each (M,) long, sorted by `index_a`.
    """
    a, b = (s.detach().cpu().double().numpy() for s in (stamps_a, stamps_b))
    index_a, index_b = association.associate(a, b, max_dt, offset)
    return torch.from_numpy(index_a), torch.from_numpy(index_b)


FORMATS = ("auto", *TRAJECTORY_FORMATS)  # auto: the layout of each sequence's dataset


def check_format(fmt: str) -> None:
    """ConfigError unless `fmt` is one of FORMATS."""
    if fmt not in FORMATS:
        raise ConfigError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")


def file_format(fmt: str, dataset: str) -> str:
    """`kitti` or `tum`, the file format of a sequence of `dataset` under the choice `fmt` (see FORMATS)."""
    check_format(fmt)
    return profile(dataset).trajectory.name if fmt == "auto" else fmt


def write_trajectory(path: str | Path, trajectory: Trajectory, fmt: str) -> Path:
    """Write `trajectory` as a `kitti` or `tum` file at `path` (parents created); returns the path."""
    TRAJECTORY_FORMATS[fmt].write(path, trajectory)
    return Path(path)
