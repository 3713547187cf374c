"""Trajectory files and TUM association."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
import torch

from dvo import geometry
from dvo.core import trajectory as numpy_reader
from dvo.core.poses import orthonormality_error, rotation_angle
from dvo.errors import FormatError
from dvo.trajectory import Trajectory, associate, read_kitti, read_tum, write_kitti, write_tum
from tests.reference import take_greedily

KITTI_LINE = "1 0 0 0.5 0 1 0 0.25 0 0 1 2"
TUM_HEADER = "# timestamp tx ty tz qx qy qz qw"


def random_poses(n: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return geometry.pose_from_vec(torch.randn(n, 6, generator=g, dtype=torch.float64))


def associate_all_pairs(a: list[float], b: list[float], max_dt: float, offset: float = 0.0) -> list[tuple]:
    """Reference: `associate.py` of the TUM tools, all pairs sorted by (|dt|, a, b), taken greedily."""
    candidates = [(abs(x - (y + offset)), x, y) for x in a for y in b if abs(x - (y + offset)) < max_dt]
    return take_greedily(candidates, a, b)


def test_kitti_round_trip(tmp_path):
    trajectory = Trajectory(random_poses(20))
    write_kitti(tmp_path / "poses.txt", trajectory)
    back = read_kitti(tmp_path / "poses.txt")
    assert back.timestamps is None
    assert torch.equal(back.poses, trajectory.poses)
    assert len((tmp_path / "poses.txt").read_text().splitlines()) == 20


def test_tum_round_trip(tmp_path):
    stamps = 1311868164.25 + torch.arange(30, dtype=torch.float64) / 30
    trajectory = Trajectory(random_poses(30, seed=1), stamps)
    write_tum(tmp_path / "traj.txt", trajectory)
    back = read_tum(tmp_path / "traj.txt")
    assert torch.equal(back.timestamps, stamps)
    torch.testing.assert_close(back.poses, trajectory.poses, rtol=0, atol=1e-12)


def test_tum_reads_commas_comments_and_normalises_quaternions(tmp_path):
    path = tmp_path / "traj.txt"
    path.write_text(f"{TUM_HEADER}\n1.0,1,2,3,0,0,0,1.001  # a comment\n\n  # another\n2.0 1 2 3 0 0 0.7071 0.7071\n")
    trajectory = read_tum(path)
    assert trajectory.positions.tolist() == [[1, 2, 3], [1, 2, 3]]
    assert float(orthonormality_error(trajectory.poses[:, :3, :3]).max()) < 1e-12
    assert math.isclose(float(rotation_angle(trajectory.poses[1])), math.pi / 2, rel_tol=1e-9)


@pytest.mark.parametrize(
    ("reader", "text", "line", "message"),
    [
        (read_kitti, f"{KITTI_LINE}\n1 0 0 0 0 1 0 0 0 0 1\n", 2, "expected 12 numbers, found 11"),
        (read_kitti, f"{KITTI_LINE}\n{KITTI_LINE}\n1 0 0 x 0 1 0 0 0 0 1 0\n", 3, "not a number: 'x'"),
        (read_kitti, f"{KITTI_LINE}\n1 0 0 nan 0 1 0 0 0 0 1 0\n", 2, "non-finite"),
        (read_kitti, f"{KITTI_LINE}\n2 0 0 0 0 1 0 0 0 0 1 0\n", 2, "not orthonormal"),
        (read_kitti, "\n\n", None, "no poses"),
        (read_tum, f"{TUM_HEADER}\n1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n", 3, "timestamp decreases"),
        (read_tum, f"{TUM_HEADER}\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0.5 1\n", 3, "unit norm"),
        (read_tum, f"{TUM_HEADER}\n1.0 0 0 0 0 0 1\n", 2, "expected 8 numbers, found 7"),
        (read_tum, f"{TUM_HEADER}\n1.0 0 0 inf 0 0 0 1\n", 2, "non-finite"),
        (read_tum, f"{TUM_HEADER}\n# only comments\n", None, "no poses"),
        (read_tum, f"{TUM_HEADER}\n1.0 0 0 0 0 0 0 1 # trailing\n2.0 0 0 0 0 0 1\n", 3, "expected 8 numbers, found 7"),
        (read_kitti, f"# a comment\n{KITTI_LINE}\n", 1, "expected 12 numbers, found 3"),
    ],
)
def test_malformed_files_name_file_and_line(tmp_path, reader, text, line, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(FormatError) as info:
        reader(path)
    assert info.value.path == path
    assert info.value.line == line
    where = f"{path}:{line}:" if line is not None else f"{path}:"
    assert str(info.value).startswith(where)
    assert message in str(info.value)


def test_repeated_tum_stamp_keeps_the_later_line_with_a_warning(tmp_path):
    path = tmp_path / "traj.txt"
    path.write_text("1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n2.0 2 0 0 0 0 0 1\n3.0 3 0 0 0 0 0 1\n")
    with pytest.warns(UserWarning, match=r"traj.txt:2: 1 repeated timestamp"):
        trajectory = read_tum(path)
    assert trajectory.timestamps.tolist() == [1.0, 2.0, 3.0]
    assert trajectory.positions[:, 0].tolist() == [0.0, 2.0, 3.0]


@pytest.mark.parametrize("seed", range(6))
def test_association_equals_all_pairs_greedy(seed):
    rng = random.Random(seed)
    if seed % 2:  # stamps on a 1/64 s grid: many exactly tied |dt|, exercising the (|dt|, a, b) order
        a = sorted(rng.sample(range(4000), 300))
        b = sorted(rng.sample(range(4000), 250))
        a, b, max_dt, offset = [x / 64 for x in a], [x / 64 for x in b], 3 / 64, 1 / 64 * (seed % 3)
    else:  # a dense stream (ground truth) against a sparser, jittered one, as TUM files
        a = sorted({round(rng.uniform(0, 30), 4) for _ in range(900)})
        b = sorted({round(rng.uniform(0, 30), 6) for _ in range(300)})
        max_dt, offset = 0.02, 0.0
    index_a, index_b = associate(
        torch.tensor(a, dtype=torch.float64), torch.tensor(b, dtype=torch.float64), max_dt, offset
    )
    got = [(a[i], b[j]) for i, j in zip(index_a.tolist(), index_b.tolist(), strict=True)]
    assert got == associate_all_pairs(a, b, max_dt, offset)
    assert index_a.tolist() == sorted(index_a.tolist())


def test_association_of_empty_and_disjoint_lists():
    none = torch.zeros(0, dtype=torch.float64)
    assert [len(x) for x in associate(none, torch.arange(5.0, dtype=torch.float64))] == [0, 0]
    far = associate(torch.arange(5.0, dtype=torch.float64), 100 + torch.arange(5.0, dtype=torch.float64))
    assert [len(x) for x in far] == [0, 0]


def test_real_files(shared_data):
    folder = shared_data / "trajectories"
    assert read_kitti(folder / "kitti_gt" / "00.txt").poses.shape == (4541, 4, 4)
    assert len(read_kitti(folder / "estimates" / "KITTI_00_ORB.txt")) == 4541
    with pytest.warns(UserWarning, match="repeated timestamp"):  # the real fr2/desk file repeats one stamp
        gt = read_tum(folder / "estimates" / "fr2_desk_groundtruth.txt")
    assert len(gt) == 20956
    est = read_tum(folder / "estimates" / "fr2_desk_ORB.txt")
    assert est.poses.dtype == torch.float64 and len(est) == 2893
    assert len(associate(gt.timestamps, est.timestamps)[0]) == 2223


@pytest.mark.parametrize(
    ("data", "what"),
    [
        (f"{TUM_HEADER}\n1.0 0 0 0 0 0 0 1\n".encode("utf-16"), "byte 0xff at offset 0"),  # with its BOM
        (f"{TUM_HEADER}\n1.0 0 0 0 0 0 0 1\n".encode("utf-16-le"), "NUL byte at offset 1"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "byte 0x89 at offset 0"),
    ],
)
@pytest.mark.parametrize("reader", [read_kitti, read_tum])
def test_files_that_are_not_text_name_the_file(tmp_path, reader, data, what):
    path = tmp_path / "trajectory.txt"
    path.write_bytes(data)
    with pytest.raises(FormatError, match="not a text trajectory file") as info:
        reader(path)
    assert str(info.value).startswith(f"{path}: ") and what in str(info.value)


def test_numpy_readers_give_the_tensors_values(tmp_path):
    """`dvo.core.trajectory` is the one reader: `dvo.trajectory` wraps its arrays as tensors."""
    path = tmp_path / "traj.txt"
    write_tum(path, Trajectory(random_poses(10, seed=2), torch.arange(10, dtype=torch.float64) / 10))
    arrays, tensors = numpy_reader.read_tum(path), read_tum(path)
    assert isinstance(arrays.poses, np.ndarray) and isinstance(arrays.timestamps, np.ndarray)
    assert np.array_equal(arrays.poses, tensors.poses.numpy())
    assert np.array_equal(arrays.timestamps, tensors.timestamps.numpy())
    assert np.array_equal(tensors.as_numpy().poses, arrays.poses)
