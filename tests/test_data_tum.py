"""TUM RGB-D reader: the real fr1/rpy sample, association, frames without ground truth."""

import numpy as np
import pytest

from dvo.data import tum
from dvo.errors import DataError, FormatError
from tests.data.tum.data import write_tum


def test_real_fr1_rpy(shared_data):
    folder = shared_data / "tum" / "rgbd_dataset_freiburg1_rpy"
    sequence = tum.read_sequence(folder, missing_gt="error")
    assert len(sequence) == 60 and sequence.native_size == (480, 640)
    assert sequence.timestamps[0] == pytest.approx(1305031229.528748)
    assert sequence.intrinsics[0, 0] == pytest.approx(517.3)
    # The first frame's nearest ground truth line (|dt| < 0.02 s), read by hand from groundtruth.txt.
    rows = np.array([line.split() for line in (folder / "groundtruth.txt").read_text().splitlines()
                     if not line.startswith("#")], dtype=float)
    nearest = rows[np.argmin(np.abs(rows[:, 0] - sequence.timestamps[0]))]
    np.testing.assert_allclose(sequence.poses[0, :3, 3], nearest[1:4])


def test_frames_without_ground_truth_are_reported(tmp_path):
    folder = write_tum(tmp_path, frames=10, gt_gap=(0.075, 0.195))
    with pytest.warns(UserWarning, match=r"rgb.txt: 3 of 10 frames have no ground truth .* frames 3 \(.*\), 4"):
        sequence = tum.read_sequence(folder)
    assert len(sequence) == 7
    with pytest.raises(DataError, match=r"3 of 10 frames have no ground truth"):
        tum.read_sequence(folder, missing_gt="error")


def test_full_association(tmp_path):
    sequence = tum.read_sequence(write_tum(tmp_path), missing_gt="error")
    assert len(sequence) == 8 and np.isfinite(sequence.poses).all()


def test_bad_inputs(tmp_path):
    folder = write_tum(tmp_path)
    listing = folder / "rgb.txt"
    lines = listing.read_text().splitlines()
    listing.write_text("\n".join([*lines[:4], "1305031229.6 rgb/missing.png"]) + "\n")
    with pytest.raises(DataError, match=r"missing.png: image file is missing \(frame 1 of"):
        tum.read_sequence(folder)
    listing.write_text("\n".join([*lines[:4], "garbage"]) + "\n")
    with pytest.raises(FormatError, match=r"rgb.txt:5: expected 'timestamp filename'"):
        tum.read_sequence(folder)
    listing.write_text("\n".join(lines[:3]) + "\n")
    with pytest.raises(DataError, match=r"rgb.txt: sequence rgbd_dataset_freiburg1_fake has no frames"):
        tum.read_sequence(folder)


def test_unknown_camera_needs_calibration(tmp_path):
    folder = write_tum(tmp_path, name="rgbd_dataset_mine")
    with pytest.raises(DataError, match=r"no calibration.txt and no freiburg1/2/3 camera"):
        tum.read_sequence(folder)
    (folder / "calibration.txt").write_text("10 11 7.5 5.5\n")
    assert tum.read_sequence(folder).intrinsics[1, 1] == 11
