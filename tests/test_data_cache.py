"""Frame cache: equals decoding, reused, rebuilt when frames or size change, never half-written."""

import dataclasses
import json
import os

import cv2
import numpy as np
import pytest

from dvo.cli import main as dvo
from dvo.data import kitti
from dvo.data.cache import FrameCache
from dvo.data.sequence import SequenceReader
from dvo.errors import DataError
from tests.data.kitti.data import write_kitti

SIZE = (8, 12)


def test_cache_equals_decoding_and_is_reused(tmp_path):
    write_kitti(tmp_path)
    sequence = kitti.read_sequence(tmp_path, "00")
    cache = FrameCache(tmp_path / "cache")
    assert cache.lookup(sequence, SIZE) is None
    data = cache.get(sequence, SIZE)
    assert cache.lookup(sequence, SIZE) == data
    cold = SequenceReader(sequence, SIZE).frames(range(6))
    assert np.array_equal(cache.reader(sequence, SIZE).frames(range(6)).numpy(), cold.numpy())
    assert cache.get(sequence, (4, 6)) != data  # another size, another cache


def test_other_frames_of_a_sequence_have_their_own_cache(tmp_path):
    """Runs at another frame_step read every k-th frame: neither rebuild deletes the other's data."""
    write_kitti(tmp_path)
    sequence = kitti.read_sequence(tmp_path, "00")
    every_2nd = dataclasses.replace(sequence, frames=sequence.frames[::2], timestamps=sequence.timestamps[::2])
    cache = FrameCache(tmp_path / "cache")
    full, half = cache.get(sequence, SIZE), cache.get(every_2nd, SIZE)
    assert full != half and full.exists() and cache.lookup(sequence, SIZE) == full
    assert np.array_equal(np.load(half)[1], np.load(full)[2])


def test_rebuilt_when_a_frame_changes(tmp_path):
    folder = write_kitti(tmp_path)
    sequence = kitti.read_sequence(tmp_path, "00")
    cache = FrameCache(tmp_path / "cache")
    first = cache.get(sequence, SIZE)
    frame = folder / "image_2" / "000001.png"
    frame.write_bytes((folder / "image_2" / "000002.png").read_bytes())
    os.utime(frame, ns=(0, 123))
    assert cache.lookup(sequence, SIZE) is None
    second = cache.get(sequence, SIZE)
    assert second != first and not first.exists()
    assert np.array_equal(np.load(second)[1], np.load(second)[2])


def test_interrupted_build_leaves_no_valid_cache(tmp_path):
    folder = write_kitti(tmp_path)
    sequence = kitti.read_sequence(tmp_path, "00")
    cache = FrameCache(tmp_path / "cache")
    cache.get(sequence, SIZE)
    (folder / "image_2" / "000004.png").write_bytes(b"not a png")
    with pytest.raises(DataError, match=r"000004.png: image cannot be decoded"):
        cache.build(sequence, SIZE)
    assert cache.lookup(sequence, SIZE) is None
    assert sorted(p.suffix for p in (tmp_path / "cache").iterdir()) == [".npy"]  # no temp file, no manifest


def test_data_prepare_builds_then_verifies_the_cache(tmp_path, capsys):
    write_kitti(tmp_path / "kitti")
    argv = ["prepare", "--dataset", "kitti", "--root", str(tmp_path / "kitti"), "--size", "8x12",
            "--cache-dir", str(tmp_path / "cache")]
    assert dvo(["data", *argv]) == 0 and dvo(["data", *argv]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "built in" in out[0] and "up to date" in out[1]
    manifest = json.loads(next((tmp_path / "cache").glob("*.json")).read_text())
    assert manifest["key"]["size"] == [8, 12] and len(manifest["key"]["files"]) == 6


def _prepare(tmp_path, capsys) -> str:
    """`dvo data prepare` of the test KITTI sequence 00 at 8x12: its one output line."""
    argv = ["prepare", "--dataset", "kitti", "--root", str(tmp_path / "kitti"), "--size", "8x12",
            "--cache-dir", str(tmp_path / "cache")]
    assert dvo(["data", *argv]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    return line


def test_a_truncated_cache_is_rebuilt_and_the_reason_named(tmp_path, capsys):
    write_kitti(tmp_path / "kitti")
    assert "built in" in _prepare(tmp_path, capsys)
    (data,) = (tmp_path / "cache").glob("*.npy")
    good = data.read_bytes()
    data.write_bytes(good[: len(good) // 2])  # a copy cut short, a full disk
    sequence = kitti.read_sequence(tmp_path / "kitti", "00")
    assert FrameCache(tmp_path / "cache").lookup(sequence, SIZE) is None  # never served to a reader
    line = _prepare(tmp_path, capsys)
    assert "built in" in line and f"{data} is {len(good) // 2} bytes, its manifest says {len(good)}" in line
    assert data.read_bytes() == good


def test_a_scrambled_cache_is_found_by_prepare_and_rebuilt(tmp_path, capsys):
    write_kitti(tmp_path / "kitti")
    _prepare(tmp_path, capsys)
    (data,) = (tmp_path / "cache").glob("*.npy")
    good = data.read_bytes()
    data.write_bytes(good[:-64] + bytes(64))  # the same size, other frames
    line = _prepare(tmp_path, capsys)
    assert f"{data} differs from its manifest's SHA-256 (damaged)" in line
    assert data.read_bytes() == good
    assert "up to date, checksum verified" in _prepare(tmp_path, capsys)


def test_a_cache_whose_header_is_damaged_is_a_clear_error_on_read(tmp_path):
    write_kitti(tmp_path)
    sequence = kitti.read_sequence(tmp_path, "00")
    data = FrameCache(tmp_path / "cache").get(sequence, SIZE)
    data.write_bytes(b"\x00" * 16 + data.read_bytes()[16:])
    with pytest.raises(DataError, match=rf"^{data}: frame cache cannot be read \(.*\); `dvo data prepare` rebuilds"):
        SequenceReader(sequence, SIZE, data).frame(0)


def _blacken(data) -> None:
    """Zero every frame of the cache `data`, keeping its header and size (as a zeroed copy would)."""
    frames = np.load(data, mmap_mode="r+")
    frames[:] = 0
    frames.flush()


def test_an_all_black_cache_of_the_right_size_is_rebuilt_and_the_reason_named(tmp_path, capsys):
    write_kitti(tmp_path / "kitti")
    sequence = kitti.read_sequence(tmp_path / "kitti", "00")
    cache = FrameCache(tmp_path / "cache")
    data = cache.get(sequence, SIZE)
    good = data.read_bytes()
    _blacken(data)
    assert len(data.read_bytes()) == len(good)
    assert cache.problem(sequence, SIZE) == (f"{data} holds frames of one value (frames 0, 2, 3, 5: every pixel 0) "
                                             "where its source frames vary (zeroed or overwritten)")
    assert cache.lookup(sequence, SIZE) is None  # never served to a reader
    assert cache.get(sequence, SIZE) == data and data.read_bytes() == good
    _blacken(data)
    line = _prepare(tmp_path, capsys)  # prepare's checksum finds it first
    assert "built in" in line and f"{data} differs from its manifest's SHA-256 (damaged)" in line
    assert data.read_bytes() == good


def test_a_cache_of_black_source_frames_is_used(tmp_path):
    folder = write_kitti(tmp_path)
    for frame in (folder / "image_2").iterdir():
        cv2.imwrite(str(frame), np.zeros((16, 24, 3), np.uint8))
    sequence = kitti.read_sequence(tmp_path, "00")
    cache = FrameCache(tmp_path / "cache")
    data = cache.get(sequence, SIZE)
    assert cache.lookup(sequence, SIZE) == data
