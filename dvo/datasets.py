"""The dataset profiles: everything the code decides by a dataset's name, in one registry.

A `DatasetProfile` says how a dataset's trajectory files are written (`TrajectoryFormat`), how its
trajectories are judged (`Evaluation`: the KITTI devkit's segment drift or the TUM tools' RPE), on which
plane they are drawn, the paper's rotation weight k of its loss, how its sequences are listed and read,
and whether `dvo synth` renders it (`SyntheticLayout`). `profile(name)` looks one up; the command-line
choices of datasets, formats and synthetic layouts are derived from `PROFILES`.

Adding a dataset (EuRoC, 7-Scenes) is one profile here plus one reader: a `dvo.data.<name>` module whose
`read_sequence` returns `Sequence(..., dataset=DATASET, ...)` (its own `DATASET = "<name>"`: a reader never
imports this registry back) and whose `list_sequences` lists a root,
wired in by two small functions like `_read_kitti` / `_list_kitti` below. It reuses a format and an
evaluation (its stamped ground truth converted to TUM files, say) unless it brings its own; every choice
list (`--dataset`, `--format`, `dvo synth --layout`) and the default rotation weights follow the registry.

Nothing here imports torch, lightning or the readers at import time (`dvo evaluate` runs without torch):
the readers, writers and sequence readers are imported when first called.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from dvo.core.align import AlignMode
from dvo.errors import ConfigError

if TYPE_CHECKING:
    import numpy as np
    import torch

    from dvo.core.trajectory import Trajectory
    from dvo.data.sequence import Sequence
    from dvo.render.sequence import SyntheticSequence


@dataclass(frozen=True)
class TrajectoryFormat:
    """A trajectory file format, implemented by `read_<name>` in `dvo.core.trajectory` (numpy) and
    `read_<name>` / `write_<name>` in `dvo.trajectory` (torch), looked up when called.

    Attributes:
        name: the format's name in options and JSON (`--format kitti`).
        timestamped: whether lines carry timestamps; without them line i is frame i, so an estimate
            is paired with the ground truth line by line and must have as many poses.
    """

    name: str
    timestamped: bool

    def read(self, path: str | Path) -> Trajectory[np.ndarray]:
        """The file's trajectory as numpy arrays (`dvo.core.trajectory`)."""
        from dvo.core import trajectory as files

        reader: Callable[[str | Path], Trajectory[np.ndarray]] = getattr(files, f"read_{self.name}")
        return reader(path)

    def read_tensors(self, path: str | Path) -> Trajectory[torch.Tensor]:
        """The file's trajectory as float64 tensors (`dvo.trajectory`)."""
        from dvo import trajectory as files

        reader: Callable[[str | Path], Trajectory[torch.Tensor]] = getattr(files, f"read_{self.name}")
        return reader(path)

    def write(self, path: str | Path, trajectory: Trajectory[torch.Tensor]) -> None:
        """Write `trajectory` in this format (`dvo.trajectory`); `read` gives it back."""
        from dvo import trajectory as files

        writer: Callable[[str | Path, Trajectory[torch.Tensor]], None] = getattr(files, f"write_{self.name}")
        writer(path, trajectory)


KITTI_FORMAT = TrajectoryFormat("kitti", timestamped=False)  # 12 numbers per line: the 3x4 pose
TUM_FORMAT = TrajectoryFormat("tum", timestamped=True)  # timestamp tx ty tz qx qy qz qw


@dataclass(frozen=True)
class Evaluation:
    """An official way of judging trajectories.

    Attributes:
        main_metric: the metric of the sequence and sweep tables (`t_rel`, `rpe_trans`).
        pooled_label: the row of the value pooled over all sequences.
        default_align: the alignment of `dvo evaluate` without `--align`.
    """

    main_metric: str
    pooled_label: str
    default_align: AlignMode


# The KITTI devkit: drift t_rel (%), r_rel (deg/100 m) over 100-800 m segments, nothing aligned.
DRIFT = Evaluation("t_rel", "Pooled (all segments)", AlignMode.NONE)
# The TUM tools: ATE after association and RPE over 1 s, after an SE(3) alignment.
RPE = Evaluation("rpe_trans", "Pooled (all pairs)", AlignMode.SE3)


@dataclass(frozen=True)
class SyntheticLayout:
    """How `dvo.render` renders a dataset's on-disk layout.

    Attributes:
        prefix: sequence i of a rendered dataset is named `<prefix>NN` (NN = i:02d).
        write: `write(root, i, sequence)` writes sequence i under `root`; returns its folder.
    """

    prefix: str
    write: Callable[[Path, int, SyntheticSequence], Path]


@dataclass(frozen=True)
class DatasetProfile:
    """What the code decides by a dataset's name.

    Attributes:
        name: the dataset's name: `Sequence.dataset`, `--dataset`, keys of `rotation_weight`.
        trajectory: the format of its ground-truth files and of the predictions written for it.
        evaluation: how its trajectories are judged (`DRIFT` or `RPE`).
        plane: the plane of its top-view plots, horizontal axis first (KITTI's camera frame: `xz`).
        rotation_weight: the paper's rotation weight k of L_local and L_global (Section 4.1).
        read_sequence: `read_sequence(root, name, camera, missing_gt)`, sequence `name` of the dataset at
            `root`; `camera` is KITTI's camera folder, `missing_gt` TUM's policy for frames without
            ground truth ("drop" or "error"); a dataset ignores the options it has no use for.
        list_sequences: the names of the sequences under a root, sorted.
        synthetic: its layout of `dvo synth`, None if it has none.
    """

    name: str
    trajectory: TrajectoryFormat
    evaluation: Evaluation
    plane: str
    rotation_weight: float
    read_sequence: Callable[[Path, str, str, str], Sequence]
    list_sequences: Callable[[Path], list[str]]
    synthetic: SyntheticLayout | None = None

    @property
    def main_metric(self) -> str:
        """The metric its sequences are ranked by: `t_rel` (KITTI) or `rpe_trans` (TUM)."""
        return self.evaluation.main_metric


def _read_kitti(root: Path, name: str, camera: str, missing_gt: str) -> Sequence:
    from dvo.data import kitti

    return kitti.read_sequence(root, name, camera)


def _list_kitti(root: Path) -> list[str]:
    from dvo.data import kitti

    return kitti.list_sequences(root)


def _write_kitti_synthetic(root: Path, index: int, sequence: SyntheticSequence) -> Path:
    from dvo.render import writers

    return writers.write_kitti_sequence(root, f"{index:02d}", sequence)


def _read_tum(root: Path, name: str, camera: str, missing_gt: str) -> Sequence:
    from dvo.data import tum

    return tum.read_sequence(root / name, missing_gt)


def _list_tum(root: Path) -> list[str]:
    from dvo.data import tum

    return tum.list_sequences(root)


def _write_tum_synthetic(root: Path, index: int, sequence: SyntheticSequence) -> Path:
    from dvo.render import writers

    epoch = writers.TUM_EPOCH + index * writers.TUM_SEQUENCE_GAP  # stamps of different sequences never meet
    return writers.write_tum_sequence(root, f"{index:02d}", sequence, epoch)


KITTI = DatasetProfile(
    name="kitti",
    trajectory=KITTI_FORMAT,
    evaluation=DRIFT,
    plane="xz",
    rotation_weight=100.0,
    read_sequence=_read_kitti,
    list_sequences=_list_kitti,
    synthetic=SyntheticLayout("", _write_kitti_synthetic),
)
TUM = DatasetProfile(
    name="tum",
    trajectory=TUM_FORMAT,
    evaluation=RPE,
    plane="xy",
    rotation_weight=1.0,
    read_sequence=_read_tum,
    list_sequences=_list_tum,
    synthetic=SyntheticLayout("rgbd_dataset_synth_", _write_tum_synthetic),
)

PROFILES: dict[str, DatasetProfile] = {p.name: p for p in (KITTI, TUM)}
TRAJECTORY_FORMATS: dict[str, TrajectoryFormat] = {p.trajectory.name: p.trajectory for p in PROFILES.values()}
SYNTHETIC_LAYOUTS = tuple(name for name, p in PROFILES.items() if p.synthetic is not None)


def profile(name: str) -> DatasetProfile:
    """The profile of dataset `name`; ConfigError naming the known datasets if there is none."""
    if name not in PROFILES:
        raise ConfigError(f"unknown dataset {name!r}: expected one of {', '.join(PROFILES)}")
    return PROFILES[name]


def synthetic_layout(name: str) -> SyntheticLayout:
    """The synthetic layout of dataset `name`; ConfigError naming the layouts if it has none."""
    layout = profile(name).synthetic
    if layout is None:
        raise ConfigError(f"dataset {name!r} has no synthetic layout: expected one of {', '.join(SYNTHETIC_LAYOUTS)}")
    return layout
