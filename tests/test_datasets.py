"""The dataset registry `dvo.datasets`: complete, consistent profiles, and the choices derived from it."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from dvo.core.align import AlignMode
from dvo.datasets import (
    DRIFT,
    PROFILES,
    RPE,
    SYNTHETIC_LAYOUTS,
    TRAJECTORY_FORMATS,
    DatasetProfile,
    profile,
    synthetic_layout,
)
from dvo.errors import ConfigError
from dvo.geometry import euler_to_rotmat, make_pose
from dvo.trajectory import Trajectory, read_kitti, read_tum

# What the string branches decided before the registry: format, plane, main metric, k, synthetic prefix.
EXPECTED = {
    "kitti": ("kitti", "xz", "t_rel", 100.0, ""),
    "tum": ("tum", "xy", "rpe_trans", 1.0, "rgbd_dataset_synth_"),
}


def _trajectory(n: int = 5) -> Trajectory[torch.Tensor]:
    """n poses turning and moving on all axes, at irregular (TUM-like Unix) timestamps."""
    steps = torch.arange(n, dtype=torch.float64)
    rotations = euler_to_rotmat(torch.stack([0.1 * steps, -0.2 * steps, 0.3 * steps], dim=-1))
    translations = torch.stack([steps, 0.5 * steps**2, -0.25 * steps], dim=-1)
    stamps = 1_600_000_000.0 + 0.1 * steps + 0.003 * steps**2
    return Trajectory(make_pose(rotations, translations), stamps)


def test_the_registry_holds_what_the_branches_decided() -> None:
    assert list(PROFILES) == list(EXPECTED)
    for name, (fmt, plane, metric, k, prefix) in EXPECTED.items():
        p = profile(name)
        synthetic = synthetic_layout(name)
        assert (p.trajectory.name, p.plane, p.main_metric, p.rotation_weight, synthetic.prefix) == (
            fmt, plane, metric, k, prefix)
    assert profile("kitti").evaluation is DRIFT and profile("tum").evaluation is RPE
    assert DRIFT.default_align is AlignMode.NONE and RPE.default_align is AlignMode.SE3
    assert not profile("kitti").trajectory.timestamped and profile("tum").trajectory.timestamped


@pytest.mark.parametrize("name", PROFILES)
def test_every_profile_is_complete(name: str) -> None:
    p = profile(name)
    assert isinstance(p, DatasetProfile) and p.name == name
    assert TRAJECTORY_FORMATS[p.trajectory.name] is p.trajectory
    assert p.evaluation in (DRIFT, RPE) and p.main_metric == p.evaluation.main_metric
    assert len(p.plane) == 2 and set(p.plane) <= set("xyz") and p.plane[0] != p.plane[1]
    assert math.isfinite(p.rotation_weight) and p.rotation_weight > 0
    assert callable(p.read_sequence) and callable(p.list_sequences)
    with pytest.raises(AttributeError):
        p.plane = "xy"  # frozen


@pytest.mark.parametrize("name", PROFILES)
def test_the_format_reads_back_what_it_writes(name: str, tmp_path) -> None:
    fmt = profile(name).trajectory
    written = _trajectory()
    path = tmp_path / f"{name}.txt"
    fmt.write(path, written)
    numpy, tensors = fmt.read(path), fmt.read_tensors(path)
    assert isinstance(numpy.poses, np.ndarray) and isinstance(tensors.poses, torch.Tensor)
    np.testing.assert_allclose(numpy.poses, written.poses.numpy(), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tensors.poses.numpy(), numpy.poses)
    if fmt.timestamped:
        assert numpy.timestamps is not None and tensors.timestamps is not None
        np.testing.assert_array_equal(numpy.timestamps, written.timestamps.numpy())
        np.testing.assert_array_equal(tensors.timestamps.numpy(), numpy.timestamps)
    else:
        assert numpy.timestamps is None and tensors.timestamps is None


@pytest.mark.parametrize("name", SYNTHETIC_LAYOUTS)
def test_a_synthetic_layout_is_what_the_dataset_reader_lists_and_reads(name: str, tmp_path) -> None:
    from dvo.render import make_sequence

    frames = 3
    synthetic_layout(name).write(tmp_path, 0, make_sequence(frames, (16, 24), "car", seed=0))
    p = profile(name)
    assert p.list_sequences(tmp_path) == [f"{synthetic_layout(name).prefix}00"]
    sequence = p.read_sequence(tmp_path, p.list_sequences(tmp_path)[0], "image_2", "error")
    assert sequence.dataset == name and len(sequence) == frames and sequence.poses is not None


def test_an_unknown_dataset_is_a_one_line_error_naming_the_known_ones() -> None:
    with pytest.raises(ConfigError) as error:
        profile("euroc")
    assert str(error.value) == "unknown dataset 'euroc': expected one of kitti, tum"
    with pytest.raises(ConfigError, match=r"^unknown dataset 'KITTI': expected one of kitti, tum$"):
        synthetic_layout("KITTI")


def test_choice_lists_come_from_the_registry() -> None:
    from dvo.cli.arguments import DATASETS
    from dvo.evaluation import FORMATS, POOLED_LABEL
    from dvo.lit.vo_module import PAPER_ROTATION_WEIGHT
    from dvo.render import LAYOUTS
    from dvo.trajectory import FORMATS as WRITE_FORMATS

    assert DATASETS == FORMATS == LAYOUTS == ("kitti", "tum") and WRITE_FORMATS == ("auto", "kitti", "tum")
    assert PAPER_ROTATION_WEIGHT == {"kitti": 100.0, "tum": 1.0}
    assert POOLED_LABEL == {"kitti": "Pooled (all segments)", "tum": "Pooled (all pairs)"}


def test_training_plots_draw_each_sequence_on_its_dataset_plane(monkeypatch, tmp_path) -> None:
    """The fix: `VOModule._plot_trajectories` drew TUM sequences on KITTI's x-z plane; and the test trajectory files."""
    from dvo.lit import vo_module
    from dvo.model.network import AdaptiveMemoryVO

    planes: dict[str, str] = {}
    real_top_view = vo_module.top_view

    def recording_top_view(gt, est, plane="xz", title=""):
        planes[title.split()[1]] = plane
        return real_top_view(gt, est, plane, title)

    monkeypatch.setattr(vo_module, "top_view", recording_top_view)
    module = vo_module.VOModule(AdaptiveMemoryVO(width=1 / 16))
    module.trainer = SimpleNamespace(sanity_checking=False, default_root_dir=str(tmp_path), loggers=[],
                                     global_step=0)
    gt = _trajectory(12)
    for sequence, dataset in (("street", "kitti"), ("room", "tum")):
        module.metrics["test"].update(gt.poses, gt.poses, gt.timestamps, sequence=sequence, dataset=dataset)
    module._plot_trajectories("test")
    assert planes == {"street": "xz", "room": "xy"}
    assert (tmp_path / "plots" / "test-room.png").is_file()
    # ... and the test trajectories are written in each dataset's format, TUM's with the frames' timestamps.
    module._write_trajectories()
    room = read_tum(tmp_path / "trajectories" / "tum" / "estimate" / "room.txt")
    torch.testing.assert_close(room.poses, gt.poses)
    torch.testing.assert_close(room.timestamps, gt.timestamps)
    street = read_kitti(tmp_path / "trajectories" / "kitti" / "groundtruth" / "street.txt")
    assert street.timestamps is None
    torch.testing.assert_close(street.poses, gt.poses)
