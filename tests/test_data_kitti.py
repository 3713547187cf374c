"""KITTI reader: the real sample of sequence 06, the fake layout, and every kind of bad input."""

import shutil

import numpy as np
import pytest
import torch

from dvo.data import kitti
from dvo.data.sequence import SequenceReader
from dvo.errors import DataError, FormatError
from tests.data.kitti.data import FX, write_kitti

REAL_FX, REAL_CX, REAL_CY = 707.0912, 601.8873, 183.1104


def test_real_sequence_06(shared_data):
    root = shared_data / "kitti" / "dataset"
    sequence = kitti.read_sequence(root, "06", camera="image_0")
    assert len(sequence) == 51 and sequence.native_size == (370, 1226)
    np.testing.assert_allclose(sequence.intrinsics, [[REAL_FX, 0, REAL_CX], [0, REAL_FX, REAL_CY], [0, 0, 1]])
    line = (root / "poses" / "06.txt").read_text().splitlines()[7]
    np.testing.assert_array_equal(sequence.poses[7, :3].reshape(-1), np.array(line.split(), dtype=float))
    assert sequence.timestamps[1] == pytest.approx(0.1044989)
    reader = SequenceReader(sequence, (192, 640))
    frames = reader.frames([0, 50])
    assert frames.shape == (2, 3, 192, 640) and frames.dtype == torch.uint8
    assert torch.equal(frames[:, 0], frames[:, 2])  # grey frames repeated to 3 channels
    assert reader.intrinsics[0, 0] == pytest.approx(REAL_FX * 640 / 1226, rel=1e-6)


def test_unlabelled_calib_has_no_colour_camera(shared_data, tmp_path):
    calib = shared_data / "kitti" / "dataset" / "sequences" / "06" / "calib.txt"
    assert kitti.camera_intrinsics(calib, "image_1")[0, 2] == pytest.approx(REAL_CX)
    with pytest.raises(FormatError, match=r"calib.txt: no P2 row for camera image_2 \(rows: P0, P1\)"):
        kitti.camera_intrinsics(calib, "image_2")
    write_kitti(tmp_path, labelled=False)
    with pytest.raises(FormatError, match=r"calib.txt: no P2 row"):
        kitti.read_sequence(tmp_path, "00")


def test_fake_labelled_and_unlabelled(tmp_path):
    write_kitti(tmp_path / "a", labelled=True)
    write_kitti(tmp_path / "b", labelled=False, camera="image_0")
    a = kitti.read_sequence(tmp_path / "a", "00")
    b = kitti.read_sequence(tmp_path / "b", "00", camera="image_0")
    np.testing.assert_array_equal(a.intrinsics, b.intrinsics)
    assert a.intrinsics[0, 0] == FX and len(a) == 6 and a.poses.shape == (6, 4, 4)
    assert kitti.list_sequences(tmp_path / "a") == ["00"]


def test_sequence_without_poses_reads_for_prediction(tmp_path):
    write_kitti(tmp_path, name="11", poses=False)
    assert kitti.read_sequence(tmp_path, "11").poses is None


def test_missing_image(tmp_path):
    folder = write_kitti(tmp_path)
    (folder / "image_2" / "000003.png").unlink()
    with pytest.raises(DataError, match=r"000003.png: image file is missing \(frame 3 of sequence 00"):
        kitti.read_sequence(tmp_path, "00")


def test_a_root_one_level_off_names_the_folder_to_pass(tmp_path):
    write_kitti(tmp_path / "dataset")
    hint = r".* has no sequences/ folder: pass the folder that holds sequences/ and poses/ \(.*dataset\?\)"
    for root in (tmp_path / "dataset" / "sequences", tmp_path):  # the sequences folder itself, and the one above
        with pytest.raises(DataError, match=rf"KITTI sequence 00 is missing; {hint}"):
            kitti.read_sequence(root, "00")
        with pytest.raises(DataError, match=rf"no KITTI sequences folder; {hint}"):
            kitti.list_sequences(root)


def test_a_camera_the_sequence_lacks_names_those_it_has(tmp_path):
    write_kitti(tmp_path, camera="image_0")
    (tmp_path / "sequences" / "00" / "image_1").mkdir()
    with pytest.raises(DataError, match=r"00/image_2: sequence 00 has no camera folder image_2; it has image_0, "
                                        r"image_1 \(choose one with --camera"):
        kitti.read_sequence(tmp_path, "00")


def test_truncated_image(tmp_path):
    folder = write_kitti(tmp_path)
    frame = folder / "image_2" / "000002.png"
    frame.write_bytes(frame.read_bytes()[:40])
    reader = SequenceReader(kitti.read_sequence(tmp_path, "00"))
    with pytest.raises(DataError, match=r"000002.png: image cannot be decoded"):
        reader.frame(2)


def test_image_of_wrong_size(tmp_path):
    folder = write_kitti(tmp_path)
    write_kitti(tmp_path / "other", size=(10, 24))
    (folder / "image_2" / "000004.png").write_bytes((tmp_path / "other/sequences/00/image_2/000004.png").read_bytes())
    reader = SequenceReader(kitti.read_sequence(tmp_path, "00"), (8, 12))
    with pytest.raises(DataError, match=r"000004.png: frame 4 of sequence 00 is 24x10 \(WxH\), .* are 24x16"):
        reader.frames(range(6))


def test_pose_count_differs(tmp_path):
    write_kitti(tmp_path)
    pose_file = tmp_path / "poses" / "00.txt"
    pose_file.write_text("\n".join(pose_file.read_text().splitlines()[:5]) + "\n")
    with pytest.raises(DataError, match=r"00.txt: 5 poses for the 6 frames of sequence 00"):
        kitti.read_sequence(tmp_path, "00")


@pytest.mark.parametrize(("bad", "message"), [("1 2 3", "expected 12 numbers"), ("nan " * 12, "non-finite")])
def test_malformed_or_non_finite_pose(tmp_path, bad, message):
    write_kitti(tmp_path)
    pose_file = tmp_path / "poses" / "00.txt"
    lines = pose_file.read_text().splitlines()
    lines[2] = bad
    pose_file.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=rf"00.txt:3: {message}"):
        kitti.read_sequence(tmp_path, "00")


def test_missing_calib_and_bad_times(tmp_path):
    folder = write_kitti(tmp_path)
    (folder / "times.txt").write_text("0.0\nzero\n")
    with pytest.raises(FormatError, match=r"times.txt:2: expected one timestamp"):
        kitti.read_sequence(tmp_path, "00")
    write_kitti(tmp_path)
    (folder / "calib.txt").unlink()
    with pytest.raises(DataError, match=r"calib.txt: calibration file is missing"):
        kitti.read_sequence(tmp_path, "00")


def test_a_sequence_without_times_loads_at_10_hz_with_a_warning(shared_data, tmp_path):
    """Real KITTI 06 frames in a copy that lost times.txt: the frames are counted, timestamps at 10 Hz."""
    source = shared_data / "kitti" / "dataset" / "sequences" / "06"
    folder = tmp_path / "sequences" / "06"
    folder.mkdir(parents=True)
    (folder / "image_0").symlink_to(source / "image_0")
    shutil.copy(source / "calib.txt", folder / "calib.txt")
    with pytest.warns(UserWarning, match=r"times.txt is missing: timestamps of 51 frames at 10 Hz"):
        sequence = kitti.read_sequence(tmp_path, "06", "image_0")
    assert len(sequence.frames) == 51 and sequence.poses is None
    np.testing.assert_allclose(sequence.timestamps[:3], [0.0, 0.1, 0.2])
