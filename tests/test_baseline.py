"""Classic monocular baseline: real KITTI 06 and TUM fr1/rpy frames, lost frames, the CLI.

Bounds are about twice the values measured at the native size (FAST + ORB descriptors, MAGSAC++):
KITTI 06 (51 frames, 60 m of straight driving) mean frame-to-frame rotation error 0.045 deg (max 0.15),
median translation direction error 0.33 deg, end-point error 0.54 m; TUM fr1/rpy (60 frames, 2.1 deg of
rotation and 3 mm of translation per frame) mean rotation error 0.45 deg, 58 of 59 pairs rotation-only.
"""

import json
import shutil

import cv2
import numpy as np
import pytest

from dvo import baseline
from dvo.baseline import BaselineConfig, Status, relative_errors, run_baseline
from dvo.cli import main as dvo
from dvo.data import kitti, tum
from dvo.data.sequence import Sequence
from dvo.errors import ConfigError, DataError
from dvo.trajectory import read_kitti, read_tum

KITTI_06_PATH = 59.86  # m, ground-truth path length of the 51-frame sample
FLAT_GREY = 128
SHORT = 10  # frames of the truncated KITTI copy


@pytest.fixture
def kitti_06(shared_data) -> Sequence:
    return kitti.read_sequence(shared_data / "kitti" / "dataset", "06", camera="image_0")


@pytest.fixture
def kitti_short(kitti_06, tmp_path):
    """A KITTI layout with the first SHORT frames of 06; returns (root, sequence folder)."""
    root = tmp_path / "kitti"
    folder = root / "sequences" / "06"
    (folder / "image_0").mkdir(parents=True)
    for frame in kitti_06.frames[:SHORT]:
        shutil.copy(frame, folder / "image_0" / frame.name)
    source = kitti_06.frames[0].parents[1]
    shutil.copy(source / "calib.txt", folder / "calib.txt")
    times = (source / "times.txt").read_text().splitlines()[:SHORT]
    (folder / "times.txt").write_text("\n".join(times) + "\n")
    (root / "poses").mkdir()
    poses = (source.parents[1] / "poses" / "06.txt").read_text().splitlines()[:SHORT]
    (root / "poses" / "06.txt").write_text("\n".join(poses) + "\n")
    return root, folder


def straight_ahead(gt: np.ndarray) -> np.ndarray:
    """(N, 4, 4) the trivial prior for driving: no rotation, each ground-truth step length along the optical axis."""
    lengths = baseline.gt_step_lengths(gt)
    poses = np.repeat(gt[:1], len(gt), axis=0)
    for i, length in enumerate(lengths, start=1):
        poses[i] = poses[i - 1] @ baseline.step_pose(np.eye(3), np.array([0.0, 0.0, -1.0]), length)
    return poses


def test_kitti_06_follows_ground_truth(kitti_06):
    result = run_baseline(kitti_06)
    gt = kitti_06.poses
    assert result.poses.shape == (51, 4, 4) and result.poses.dtype == np.float64
    np.testing.assert_array_equal(result.poses[0], gt[0])
    assert result.status[0] is Status.FIRST and result.n_lost == 0 and not result.lost_track
    assert all(s is Status.OK for s in result.status[1:])
    errors = relative_errors(result.poses, gt)
    assert errors["rot_mean"] < 0.1 and errors["rot_max"] < 0.5  # deg; the car turns 0.05-0.2 deg per frame
    assert errors["dir_median"] < 1.0 and errors["dir_pairs"] == 50  # deg
    end = np.linalg.norm(result.poses[-1, :3, 3] - gt[-1, :3, 3])
    trivial = np.linalg.norm(straight_ahead(gt)[-1, :3, 3] - gt[-1, :3, 3])  # 1.5 m: the road bends a little
    assert end < 0.02 * KITTI_06_PATH and end < trivial / 2


def test_tum_rpy_tracks_rotations(shared_data):
    sequence = tum.read_sequence(shared_data / "tum" / "rgbd_dataset_freiburg1_rpy", missing_gt="error")
    result = run_baseline(sequence)
    assert result.poses.shape == (60, 4, 4) and not result.lost_track
    np.testing.assert_array_equal(result.timestamps, sequence.timestamps)
    # Millimetre baselines under degrees of rotation: about half the pairs have no translation direction
    # (31 of 59 at max_depth 200; 58 at OpenCV's 50), the rotation is kept; none moved more than `MOVING`.
    assert result.status.count(Status.ROTATION_ONLY) > 20 and result.n_lost == 0 and not result.unmeasured.any()
    errors = relative_errors(result.poses, sequence.poses)
    assert errors["rot_mean"] < 1.0  # deg, against 2.1 deg of ground-truth rotation per frame
    metrics = baseline.evaluate(result, sequence)
    assert metrics["rpe_rot"] < 5.0 and metrics["n_pairs"] > 0  # deg per second; measured 2.5


def flat_sequence(tmp_path, frames: int = 6) -> Sequence:
    """A texture-less sequence (one grey level) moving 1 m per frame along z."""
    paths = []
    for i in range(frames):
        path = tmp_path / f"{i:06d}.png"
        cv2.imwrite(str(path), np.full((120, 160), FLAT_GREY, np.uint8))
        paths.append(path)
    poses = np.repeat(np.eye(4)[None], frames, axis=0)
    poses[:, 2, 3] = np.arange(frames)
    K = np.array([[100.0, 0, 80], [0, 100.0, 60], [0, 0, 1]])
    return Sequence("flat", "kitti", paths, 0.1 * np.arange(frames), poses, K, (120, 160))


def test_flat_sequence_is_lost(tmp_path):
    result = run_baseline(flat_sequence(tmp_path))
    assert result.status[1:] == [Status.FEW_FEATURES] * 5
    assert result.n_lost == 5 and result.longest_lost == 5 and result.lost_fraction == 1.0 and result.lost_track
    # Lost before any tracked pair: constant velocity has nothing to repeat, the camera stays put.
    np.testing.assert_array_equal(result.poses, np.repeat(np.eye(4)[None], 6, axis=0))


@pytest.mark.parametrize("policy", ["constant_velocity", "identity"])
def test_lost_stretch_and_policy(kitti_short, policy):
    root, folder = kitti_short
    for name in ("000004.png", "000005.png"):  # two flat frames: pairs 3-4, 4-5 and 5-6 are lost
        cv2.imwrite(str(folder / "image_0" / name), np.full((370, 1226), FLAT_GREY, np.uint8))
    sequence = kitti.read_sequence(root, "06", camera="image_0")
    result = run_baseline(sequence, config=BaselineConfig(lost_policy=policy))
    assert [s is Status.OK for s in result.status[1:]] == [True] * 3 + [False] * 3 + [True] * 3
    assert result.n_lost == 3 and result.longest_lost == 3 and result.lost_track  # 3 / 9 > 0.2
    assert not run_baseline(sequence, config=BaselineConfig(lost_fraction=0.5)).lost_track
    end = np.linalg.norm(result.poses[-1, :3, 3] - sequence.poses[-1, :3, 3])
    if policy == "constant_velocity":
        assert end < 0.3  # m; the car keeps its 1.2 m/frame
    else:
        assert end == pytest.approx(3 * 1.2, abs=0.3)  # the three lost steps are missing


def test_cli_writes_trajectory_and_summary(kitti_short, tmp_path, capsys):
    root, _ = kitti_short
    out = tmp_path / "out"
    args = ["--dataset", "kitti", "--root", str(root), "--sequences", "06", "--out", str(out),
            "--camera", "image_0", "--size", "185x613", "--lost-fraction", "0.3"]
    assert dvo(["baseline", *args]) == 0
    assert len(read_kitti(out / "06.txt")) == SHORT
    summary = json.loads((out / "06.json").read_text())
    assert summary["frames"] == SHORT and summary["n_lost"] == 0 and summary["lost_track"] is False
    assert summary["config"]["lost_fraction"] == 0.3 and len(summary["status"]) == SHORT
    assert summary["metrics"]["t_rel"] is None  # 11 m of path, no 100 m segment
    assert summary["metrics"]["relative"]["rot_mean"] < 0.5
    assert "KITTI classic baseline" in capsys.readouterr().out


def test_cli_tum_writes_stamped_trajectory(shared_data, tmp_path):
    out = tmp_path / "out"
    name = "rgbd_dataset_freiburg1_rpy"
    assert dvo(["baseline", "--dataset", "tum", "--root", str(shared_data / "tum"), "--sequences", name,
                          "--out", str(out), "--size", "240x320"]) == 0
    trajectory = read_tum(out / f"{name}.txt")
    assert len(trajectory) == 60 and float(trajectory.timestamps[0]) == pytest.approx(1305031229.528748)
    assert "rpe_trans" in json.loads((out / f"{name}.json").read_text())["metrics"]


def test_bad_inputs(tmp_path):
    with pytest.raises(ConfigError, match="detector"):
        BaselineConfig(detector="sift")
    with pytest.raises(ConfigError, match="lost_fraction"):
        BaselineConfig(lost_fraction=1.5)
    sequence = flat_sequence(tmp_path)
    sequence.poses = None
    with pytest.raises(DataError, match=r"sequence flat: .*ground truth"):
        run_baseline(sequence)


def test_longest_run():
    assert baseline.longest_run(np.array([0, 1, 1, 0, 1, 1, 1, 0], bool)) == 3
    assert baseline.longest_run(np.zeros(4, bool)) == 0
    assert baseline.longest_run(np.ones(4, bool)) == 4


def highway_pair(depths: tuple[float, float], forward: float = 1.5) -> tuple[baseline.Features, baseline.Features,
                                                                              np.ndarray]:
    """Features of 400 points `depths` m ahead seen before and after a 1.5 m step (0.2 deg yaw), KITTI's camera."""
    rng = np.random.default_rng(0)
    K = np.array([[718.9, 0.0, 607.2], [0.0, 718.9, 185.2], [0.0, 0.0, 1.0]])
    z = rng.uniform(*depths, 400)
    pixels = rng.uniform([0, 0], [1241, 376], (400, 2))
    X = np.c_[(pixels - K[:2, 2]) / K[0, 0], np.ones(400)] * z[:, None]
    yaw = np.deg2rad(0.2)
    R = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
    Xb = (X - [0.0, 0.0, forward]) @ R  # camera b: moved `forward` along z, then turned
    project = lambda P: (P[:, :2] / P[:, 2:] * K[0, 0] + K[:2, 2] + rng.normal(0, 0.1, (len(P), 2)))  # noqa: E731
    descriptors = rng.integers(0, 256, (400, 32), dtype=np.uint8)
    a = baseline.Features(project(X).astype(np.float32), descriptors)
    b = baseline.Features(project(Xb).astype(np.float32), descriptors)
    return a, b, K


def test_distant_points_give_a_translation_direction():
    """Highway footage: every point lies beyond OpenCV's 50 baselines; most within 200, they fix the direction."""
    a, b, K = highway_pair((80.0, 400.0))
    opencv = baseline.estimate_motion(a, b, K, BaselineConfig(max_depth=50.0))
    assert opencv.status is Status.ROTATION_ONLY
    motion = baseline.estimate_motion(a, b, K, BaselineConfig())
    assert motion.status is Status.OK
    assert np.degrees(np.arccos(-motion.t[2])) < 5.0  # x_b = R x_a + t: t points backwards along z


def test_rotation_only_while_moving_keeps_the_last_direction_and_counts_as_lost(tmp_path):
    steps = np.array([0.0, 1.2, 1.2, 1.2, 0.01])
    status = [Status.FIRST, Status.OK, Status.ROTATION_ONLY, Status.ROTATION_ONLY, Status.ROTATION_ONLY]
    result = baseline.BaselineResult("s", "kitti", np.zeros((5, 4, 4)), np.arange(5.0), status, steps,
                                     np.zeros(5, int), np.zeros(5, int), 1.0, BaselineConfig(lost_fraction=0.4))
    assert result.unmeasured.tolist() == [False, False, True, True, False]  # the last one barely moved
    assert result.n_lost == 0 and result.lost_fraction == 0.5 and result.lost_track
    good = baseline.PairMotion(Status.OK, np.eye(3), np.array([0.0, 0.0, -1.0]))
    turn = baseline.PairMotion(Status.ROTATION_ONLY, np.eye(3), np.zeros(3))
    step = baseline.step_of(turn, good, "identity", 1.2)
    np.testing.assert_allclose(step[:3, 3], [0.0, 0.0, 1.2])  # the last direction at the ground-truth length
    np.testing.assert_allclose(baseline.step_of(turn, None, "identity", 1.2)[:3, 3], 0.0)


def test_out_never_overwrites_the_dataset_or_foreign_files(kitti_short, tmp_path, capsys):
    root, _ = kitti_short
    gt = root / "poses" / "06.txt"
    before = gt.read_bytes()
    args = ["--dataset", "kitti", "--root", str(root), "--sequences", "06", "--camera", "image_0"]
    assert dvo(["baseline", *args, "--out", str(root / "poses")]) == 2
    assert "poses: --out lies inside the dataset --root" in capsys.readouterr().err
    assert gt.read_bytes() == before
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "06.txt").write_text("my notes\n")
    assert dvo(["baseline", *args, "--out", str(foreign)]) == 2
    assert "mine/06.txt: exists and was not written by dvo baseline" in capsys.readouterr().err
    assert (foreign / "06.txt").read_text() == "my notes\n" and not (foreign / "06.json").exists()
