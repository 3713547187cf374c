"""A user's own footage: `dvo predict-seq --dataset images` on a folder of frames and a video the test writes from a
rendered sequence, the same trajectory as from its KITTI layout, the one-line errors, and the real KITTI 06 frames
as a plain folder."""

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from dvo.cli import main as dvo
from dvo.data import kitti
from dvo.data.footage import VideoReader, read_folder
from dvo.data.images import read_rgb
from dvo.data.sequence import SequenceReader
from dvo.errors import DataError
from dvo.geometry import so3_log
from dvo.trajectory import Trajectory, read_tum

FPS = 10.0
KITTI_06_INTRINSICS = "707.0912,707.0912,601.8873,183.1104"  # calib P0 of sequence 06, at 1226x370


@pytest.fixture(scope="module")
def kitti_root(tiny_synthetic: dict[str, str]) -> Path:
    """The tiny rendered KITTI-layout dataset (sequence 02: 160 frames at 32x96)."""
    return next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))


@pytest.fixture(scope="module")
def intrinsics(kitti_root: Path) -> str:
    """`--intrinsics` of the rendered camera, from the sequence's calib.txt."""
    K = kitti.read_sequence(kitti_root, "02").intrinsics
    return ",".join(repr(float(x)) for x in (K[0, 0], K[1, 1], K[0, 2], K[1, 2]))


def _write_video(frames: list[Path], path: Path, fourcc: str) -> bool:
    """The frames as a video; False when OpenCV cannot encode `fourcc`."""
    first = read_rgb(frames[0])
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), FPS, (first.shape[1], first.shape[0]))
    if not writer.isOpened():
        return False
    for frame in frames:
        writer.write(cv2.cvtColor(read_rgb(frame), cv2.COLOR_RGB2BGR))
    writer.release()
    return path.is_file() and path.stat().st_size > 0


@pytest.fixture(scope="module")
def video(kitti_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Sequence 02 as an MP4 ('mp4v'); skips when this OpenCV cannot write one."""
    frames = sorted((kitti_root / "sequences" / "02" / "image_2").glob("*.png"))
    path = tmp_path_factory.mktemp("video") / "clip.mp4"
    if not _write_video(frames, path, "mp4v"):
        pytest.skip("this OpenCV build cannot encode MP4 ('mp4v'); the MJPG .avi case still runs")
    return path


def _predict(ckpt: Path, out: Path, *options: str) -> int:
    return dvo(["predict-seq", "--ckpt", str(ckpt), "--out", str(out), *options])


def _footage(ckpt: Path, root: Path, out: Path, intrinsics: str) -> Trajectory:
    assert _predict(ckpt, out, "--dataset", "images", "--root", str(root), "--intrinsics", intrinsics) == 0
    return read_tum(out / "trajectory.txt")


def _turn(trajectory: Trajectory) -> float:
    """Total rotation (rad) from the first pose to the last."""
    return float(so3_log(trajectory.poses[-1, :3, :3].float()).norm())


def test_a_folder_of_frames_gives_one_pose_per_frame_at_the_frame_rate(tiny_run: Path, kitti_root: Path,
                                                                       intrinsics: str, tmp_path: Path) -> None:
    folder = kitti_root / "sequences" / "02" / "image_2"
    trajectory = _footage(tiny_run / "checkpoints" / "last.ckpt", folder, tmp_path, intrinsics)
    assert len(trajectory) == len(list(folder.glob("*.png"))) == 160
    np.testing.assert_allclose(trajectory.timestamps.numpy(), np.arange(160) / FPS)
    summary = json.loads((tmp_path / "trajectory.json").read_text())
    assert summary["sequence"] == "image_2" and summary["frames"] == 160
    assert (tmp_path / "trajectory.png").stat().st_size > 0


def test_the_folder_and_the_kitti_layout_give_the_same_trajectory(tiny_run: Path, kitti_root: Path, intrinsics: str,
                                                                   tmp_path: Path) -> None:
    ckpt = tiny_run / "checkpoints" / "last.ckpt"
    folder = _footage(ckpt, kitti_root / "sequences" / "02" / "image_2", tmp_path / "folder", intrinsics)
    argv = ["--dataset", "kitti", "--root", str(kitti_root), "--sequences", "02", "--format", "tum"]
    assert _predict(ckpt, tmp_path / "kitti", *argv) == 0
    np.testing.assert_array_equal(folder.poses.numpy(), read_tum(tmp_path / "kitti" / "02.txt").poses.numpy())


def test_the_video_gives_the_trajectory_of_its_frames(tiny_run: Path, kitti_root: Path, intrinsics: str, video: Path,
                                                      tmp_path: Path) -> None:
    """Within the compression's tolerance: 5 % of the turn, and of the distance travelled."""
    ckpt = tiny_run / "checkpoints" / "last.ckpt"
    frames = _footage(ckpt, kitti_root / "sequences" / "02" / "image_2", tmp_path / "folder", intrinsics)
    clip = _footage(ckpt, video, tmp_path / "video", intrinsics)
    assert len(clip) == len(frames) == 160
    np.testing.assert_allclose(clip.timestamps.numpy(), frames.timestamps.numpy())
    assert abs(_turn(clip) - _turn(frames)) <= 0.05 * _turn(frames) + 1e-3
    distance = float(frames.poses[:, :3, 3].diff(dim=0).norm(dim=1).sum())
    assert float((clip.poses[-1, :3, 3] - frames.poses[-1, :3, 3]).norm()) <= 0.05 * distance


def test_a_video_streams_in_chunks_and_reads_back(kitti_root: Path, tmp_path: Path) -> None:
    """MJPG in an AVI (near-lossless): frames as the files', decoded forward chunk by chunk, reopened to go back."""
    frames = sorted((kitti_root / "sequences" / "02" / "image_2").glob("*.png"))[:12]
    path = tmp_path / "clip.avi"
    if not _write_video(frames, path, "MJPG"):
        pytest.skip("this OpenCV build cannot encode MJPG")
    K = kitti.read_sequence(kitti_root, "02").intrinsics
    reader = VideoReader(path, K, FPS)
    assert len(reader) == 12 and reader.size == (32, 96) and reader.poses is None
    chunks = [reader.frames(range(a, min(a + 5, 12))) for a in range(0, 12, 5)]
    assert [len(c) for c in chunks] == [5, 5, 2]
    expected = SequenceReader(read_folder(frames[0].parent, K, FPS)).frames(range(12))
    decoded = np.concatenate([c.numpy() for c in chunks])
    assert np.abs(decoded.astype(int) - expected.numpy().astype(int)).mean() < 8  # JPEG's loss
    np.testing.assert_array_equal(reader.frames([3]).numpy(), decoded[3:4])  # backwards: reopened


def test_a_folder_sorts_numbers_as_numbers(tmp_path: Path) -> None:
    image = np.zeros((4, 6, 3), np.uint8)
    for name in ("f10.png", "f2.png", "f1.png", "notes.txt"):
        (tmp_path / name).write_bytes(cv2.imencode(".png", image)[1].tobytes() if name.endswith("png") else b"x")
    sequence = read_folder(tmp_path, np.eye(3), FPS)
    assert [p.name for p in sequence.frames] == ["f1.png", "f2.png", "f10.png"]
    assert sequence.native_size == (4, 6) and sequence.dataset == "images"


def _error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """The one line `dvo` writes to stderr for `argv`, which must exit with status 2."""
    capsys.readouterr()
    assert dvo(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_footage_errors_are_one_line_naming_the_file(tiny_run: Path, kitti_root: Path, intrinsics: str,
                                                     tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ckpt = str(tiny_run / "checkpoints" / "last.ckpt")
    base = ["predict-seq", "--ckpt", ckpt, "--out", str(tmp_path / "out"), "--dataset", "images"]
    frames = tmp_path / "frames"
    shutil.copytree(kitti_root / "sequences" / "02" / "image_2", frames)
    (frames / "000007.png").write_bytes(b"not a png")
    line = _error(capsys, [*base, "--root", str(frames), "--intrinsics", intrinsics])
    assert str(frames / "000007.png") in line and "cannot be decoded" in line
    (tmp_path / "clip.mp4").write_text("not a video\n")
    line = _error(capsys, [*base, "--root", str(tmp_path / "clip.mp4"), "--intrinsics", intrinsics])
    assert str(tmp_path / "clip.mp4") in line and "not a video" in line
    (tmp_path / "empty").mkdir()
    line = _error(capsys, [*base, "--root", str(tmp_path / "empty"), "--intrinsics", intrinsics])
    assert str(tmp_path / "empty") in line and "no image files" in line
    line = _error(capsys, [*base, "--root", str(tmp_path / "missing"), "--intrinsics", intrinsics])
    assert str(tmp_path / "missing") in line
    assert "needs --intrinsics" in _error(capsys, [*base, "--root", str(frames)])
    for bad in ("707,707,600", "a,b,c,d", "707,707,600,-1", "707,707,600,inf"):
        assert "expected 4 positive numbers" in _error(capsys, [*base, "--root", str(frames), "--intrinsics", bad])
    line = _error(capsys, [*base, "--root", str(frames), "--intrinsics", intrinsics, "--sequences", "02"])
    assert "--sequences is not for --dataset images" in line
    assert not (tmp_path / "out").exists()


def test_datasets_need_sequences_and_refuse_footage_options(tiny_run: Path, kitti_root: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    base = ["predict-seq", "--ckpt", str(tiny_run / "checkpoints" / "last.ckpt"), "--out", str(tmp_path),
            "--dataset", "kitti", "--root", str(kitti_root)]
    assert "needs --sequences" in _error(capsys, base)
    assert "--intrinsics is for --dataset images" in _error(capsys, [*base, "--sequences", "02", "--intrinsics",
                                                                     "1,1,1,1"])
    with pytest.raises(SystemExit) as exit_:  # `dvo baseline` needs ground truth: images is not among its choices
        dvo(["baseline", "--dataset", "images", "--root", str(tmp_path), "--out", str(tmp_path / "b")])
    assert exit_.value.code == 2 and "invalid choice: 'images'" in capsys.readouterr().err


def test_the_frame_of_a_folder_that_changes_size_is_named(tmp_path: Path) -> None:
    for i, shape in enumerate([(4, 6, 3), (4, 6, 3), (5, 6, 3)]):
        (tmp_path / f"{i}.png").write_bytes(cv2.imencode(".png", np.zeros(shape, np.uint8))[1].tobytes())
    reader = SequenceReader(read_folder(tmp_path, np.eye(3), FPS))
    with pytest.raises(DataError, match=r"2.png: frame 2 .* is 6x5"):
        reader.frames(range(3))


def test_real_kitti_06_frames_as_a_plain_folder(shared_data: Path, tiny_run: Path, tmp_path: Path) -> None:
    """The 51 real frames of KITTI 06 (1226x370 grey) with `--intrinsics` give the trajectory of the KITTI layout:
    the same frames resampled to the network's camera."""
    root = shared_data / "kitti" / "dataset"
    ckpt = tiny_run / "checkpoints" / "last.ckpt"
    folder = _footage(ckpt, root / "sequences" / "06" / "image_0", tmp_path / "folder", KITTI_06_INTRINSICS)
    assert len(folder) == 51 and (tmp_path / "folder" / "trajectory.png").is_file()
    argv = ["--dataset", "kitti", "--root", str(root), "--sequences", "06", "--camera", "image_0", "--format", "tum"]
    assert _predict(ckpt, tmp_path / "kitti", *argv) == 0
    np.testing.assert_array_equal(folder.poses.numpy(), read_tum(tmp_path / "kitti" / "06.txt").poses.numpy())
