"""FlyingChairs: the 9 real pairs, .flo round trip, split mismatches."""

import numpy as np
import pytest

from dvo.data.chairs import ChairsDataset, list_pairs, read_flo, write_flo
from dvo.errors import DataError, FormatError
from tests.data.chairs.data import write_chairs


def test_real_pairs(shared_data):
    root = shared_data / "flyingchairs" / "FlyingChairs_release"
    dataset = ChairsDataset(root, "train")
    assert len(dataset) == 9
    item = dataset[0]
    assert item["images"].shape == (2, 3, 384, 512) and item["flow"].shape == (2, 384, 512)
    flow = read_flo(root / "data" / "00001_flow.flo")
    # Statistics a user can recompute with any .flo reader.
    np.testing.assert_allclose(flow.reshape(-1, 2).mean(0), [-1.0448, -1.9141], atol=1e-3)
    assert np.abs(flow).max() == pytest.approx(75.656, abs=1e-2)
    with pytest.raises(DataError, match=r"FlyingChairs_train_val.txt: the val split is empty"):
        ChairsDataset(root, "val")


def test_flo_round_trip_and_truncation(tmp_path):
    flow = np.random.default_rng(0).normal(size=(5, 7, 2)).astype(np.float32)
    write_flo(tmp_path / "a.flo", flow)
    np.testing.assert_array_equal(read_flo(tmp_path / "a.flo"), flow)
    (tmp_path / "b.flo").write_bytes((tmp_path / "a.flo").read_bytes()[:-4])
    with pytest.raises(FormatError, match=r"b.flo: 288 bytes, expected 292 for 7x5 flow"):
        read_flo(tmp_path / "b.flo")


def test_split_mismatch_names_both_counts(tmp_path):
    release = write_chairs(tmp_path)
    assert [len(list_pairs(release, s)) for s in ("train", "val", "all")] == [2, 1, 3]
    (release / "FlyingChairs_train_val.txt").write_text("1\n1\n1\n1\n")
    with pytest.raises(DataError, match=r"4 lines for the 3 pairs"):
        list_pairs(release, "train")
