"""Windows and DataModules: the batch contract of docs/architecture.md, splits, sequences(), mixing."""

import inspect
from collections import Counter

import numpy as np
import pytest
import torch

from dvo.data import kitti
from dvo.data.datamodules import KittiDataModule, MixedDataModule, SyntheticDataModule, TumDataModule, render_once
from dvo.data.sequence import SequenceReader
from dvo.data.windows import WindowDataset
from dvo.errors import ConfigError, DataError
from tests.data.kitti.data import write_kitti
from tests.data.tum.data import write_tum


@pytest.fixture
def kitti_root(tmp_path):
    write_kitti(tmp_path / "kitti", "00", frames=9)
    write_kitti(tmp_path / "kitti", "01", frames=7, seed=1)
    return tmp_path / "kitti"


def test_window_contents(kitti_root):
    reader = SequenceReader(kitti.read_sequence(kitti_root, "00"), (8, 12))
    windows = WindowDataset([reader], seq_len=3, stride=2, skips=[1, 2])
    assert [(s, k) for _, s, k in windows.windows] == [(0, 1), (2, 1), (4, 1), (6, 1), (0, 2), (2, 2), (4, 2)]
    item = windows[5]  # start 2, skip 2: frames 2, 4, 6
    assert item["images"].shape == (3, 3, 8, 12) and item["images"].dtype == torch.uint8
    assert item["frame_index"].tolist() == [2, 4, 6]
    assert torch.allclose(item["poses"][0], torch.eye(4))
    T = reader.poses[[2, 4, 6]]
    assert torch.allclose(item["poses"][2].double(), torch.linalg.inv(T[0]) @ T[2], atol=1e-6)
    assert torch.allclose(item["rel_poses"][1].double(), torch.linalg.inv(T[1]) @ T[2], atol=1e-6)
    assert item["timestamps"].dtype == torch.float64 and item["sequence"] == "00" and item["dataset"] == "kitti"
    assert torch.equal(item["images"][1], reader.frames([4])[0])


def test_sequence_shorter_than_window(kitti_root):
    reader = SequenceReader(kitti.read_sequence(kitti_root, "01"))
    with pytest.raises(DataError, match=r"sequence 01 \(kitti\) has 7 frames, shorter than a window of 4 frames "
                                        r"at skip 3 \(10 frames\)"):
        WindowDataset([reader], seq_len=4, skips=[1, 3])


def test_kitti_datamodule_batches_and_sequences(kitti_root, tmp_path):
    dm = KittiDataModule(str(kitti_root), train_sequences=["00"], val_sequences=["01"], test_sequences=[],
                         image_size=[8, 12], seq_len=3, batch_size=2, cache_dir=str(tmp_path / "cache"))
    dm.prepare_data()
    batch = next(iter(dm.train_dataloader()))
    assert batch["images"].shape == (2, 3, 3, 8, 12) and batch["intrinsics"].shape == (2, 3, 3)
    assert batch["rel_poses"].shape == (2, 2, 4, 4) and batch["dataset"] == ["kitti", "kitti"]
    whole = next(iter(dm.val_dataloader()))
    assert whole["images"].shape == (1, 7, 3, 8, 12) and whole["poses"].shape == (1, 7, 4, 4)
    (reader,) = dm.sequences("val")
    assert reader.name == "01" and len(reader) == 7 and reader.poses.shape == (7, 4, 4)
    assert torch.equal(reader.frames(range(2, 5)), whole["images"][0, 2:5])
    with pytest.raises(DataError, match=r"KittiDataModule: the test split lists no sequences"):
        dm.test_dataloader()


def test_tum_datamodule_reads_fake_layout(tmp_path):
    write_tum(tmp_path / "tum", frames=8)
    dm = TumDataModule(str(tmp_path / "tum"), train_sequences=["rgbd_dataset_freiburg1_fake"], val_sequences=[],
                       test_sequences=[], image_size=[6, 8], seq_len=4, batch_size=5, cache_dir=None)
    batch = next(iter(dm.train_dataloader()))
    assert batch["images"].shape == (5, 4, 3, 6, 8) and set(batch["dataset"]) == {"tum"}


def test_synthetic_and_mixed(tmp_path):
    common = {"root": str(tmp_path / "synth"), "sequences": 2, "frames": 8}
    dm = SyntheticDataModule(**common, image_size=[16, 32], seq_len=3, cache_dir=str(tmp_path / "cache"))
    dm.prepare_data()
    assert len(dm.train_dataset()) == 6 and [r.name for r in dm.sequences("val")] == ["01"]
    assert (dm.folder / ".complete").is_file()
    mixed = MixedDataModule({"car": {"kind": "synthetic", **common},
                             "room": {"kind": "synthetic", **common, "layout": "tum", "motion": "handheld"}},
                            image_size=[16, 32], weights={"car": 3.0, "room": 1.0}, epoch_size=400, seq_len=3,
                            batch_size=400, cache_dir=str(tmp_path / "cache"))
    counts = Counter(next(iter(mixed.train_dataloader()))["dataset"])
    assert counts["kitti"] + counts["tum"] == 400 and 0.65 < counts["kitti"] / 400 < 0.85
    assert [r.dataset for r in mixed.sequences("test")] == ["kitti", "tum"]
    # one contract: the evaluation window follows seq_len, `dvo predict` reads the test split
    assert mixed.seq_len == 3 and [b["dataset"][0] for b in mixed.predict_dataloader()] == ["kitti", "tum"]
    with pytest.raises(ConfigError, match=r"component a: \['seq_len'\] are shared settings"):
        MixedDataModule({"a": {"kind": "synthetic", "seq_len": 5}}, image_size=[16, 32])


def test_intrinsics_scale_with_resize(kitti_root):
    sequence = kitti.read_sequence(kitti_root, "00")
    K = SequenceReader(sequence, (32, 48)).intrinsics.double().numpy()
    np.testing.assert_allclose(K[:2, 2], (sequence.intrinsics[:2, 2] + 0.5) * 2 - 0.5)
    assert K[0, 0] == pytest.approx(2 * sequence.intrinsics[0, 0])


def test_synthetic_separate_test_set(tmp_path):
    common = {"root": str(tmp_path / "synth"), "sequences": 3, "frames": 6, "image_size": [16, 32], "seq_len": 3,
              "cache_dir": str(tmp_path / "cache")}
    dm = SyntheticDataModule(**common, test_count=2, test_frames=9)
    dm.prepare_data()
    assert [r.name for r in dm.sequences("val")] == ["02"]
    test = dm.sequences("test")
    assert [r.name for r in test] == ["test-00", "test-01"] and [len(r) for r in test] == [9, 9]
    # another seed: other motion than the training sequence of the same index
    train0 = dm.read_sequence("00").poses
    assert not np.allclose(dm.read_sequence("test-00").poses[:6], train0)
    with pytest.raises(ConfigError, match="test_seed must differ from seed"):
        SyntheticDataModule(**common, test_count=1, test_seed=0)
    # another test set: texture-less, at every 2nd frame; only it is rendered, not new training data
    other = SyntheticDataModule(**{**common, "sequences": 7}, test_count=1, test_frames=9,
                                test_textureless_fraction=0.5, frame_step=2)
    (reader,) = other.sequences("test")
    assert len(reader) == 5 and reader.timestamps[1] == pytest.approx(2 * dm.sequences("test")[0].timestamps[1])
    assert other.folders["test-"].name.endswith("-tl0.5") and not other.folder.exists()


def test_train_phases_start_a_window_at_every_frame(tmp_path):
    """At frame_step 3, `train_phases` gives training windows from all 3 phases of the footage (every frame starts
    one, its frames 3 apart), where by default only every 3rd frame is seen; validation stays at phase 0."""
    common = {"root": str(tmp_path / "synth"), "layout": "tum", "motion": "handheld", "sequences": 3, "frames": 12,
              "image_size": [16, 24], "seq_len": 2, "cache_dir": str(tmp_path / "cache"), "frame_step": 3}
    plain, phases = SyntheticDataModule(**common), SyntheticDataModule(**common, train_phases=True)
    footage = SyntheticDataModule(**{**common, "frame_step": 1}).sequences("train")
    full = {r.name: r.timestamps for r in footage}

    def starts(dm: SyntheticDataModule) -> dict[str, list[int]]:
        """Sequence -> the footage's frames that start a training window (each window's frames 3 apart)."""
        found: dict[str, list[int]] = {}
        for item in dm.train_dataset():
            frames = [int(torch.searchsorted(full[item["sequence"]], t)) for t in item["timestamps"]]
            assert torch.equal(full[item["sequence"]][frames], item["timestamps"]) and frames[1] - frames[0] == 3
            found.setdefault(item["sequence"], []).append(frames[0])
        return {name: sorted(frames) for name, frames in found.items()}

    assert starts(plain) == {name: [0, 3, 6] for name in full}
    assert starts(phases) == {name: list(range(9)) for name in full}
    # the pose labels of a phase-1 window are the footage's motion over those frames
    window = phases.train_dataset()[len(plain.train_dataset())]
    poses = footage[0].poses
    expected = torch.linalg.inv(poses[1]) @ poses[4]
    assert torch.allclose(window["rel_poses"][0].double(), expected, atol=1e-6)
    assert [len(r) for r in phases.sequences("val")] == [len(r) for r in plain.sequences("val")] == [4]
    with pytest.raises(DataError, match="too few for frame_step 3 from frame 2"):
        SyntheticDataModule(**{**common, "frames": 7}, train_phases=True).train_dataset()


def test_render_once_renders_once_while_others_wait(tmp_path):
    """Two processes' worth of callers (threads, each its own lock handle) on one dataset: one renders, the
    other waits for it and finds the dataset complete."""
    import threading
    import time

    calls = []

    def render(out):
        calls.append(out.name)
        time.sleep(0.3)
        out.mkdir()
        (out / "frame").write_text("x")

    folder = tmp_path / "set"
    threads = [threading.Thread(target=render_once, args=(folder, render)) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert calls == ["set.partial"] and (folder / ".complete").is_file() and (folder / "frame").read_text() == "x"
    assert not (tmp_path / "set.partial").exists()


@pytest.mark.parametrize("resume", [True, False])
def test_render_once_resumes_an_interrupted_render_only_when_asked(tmp_path, resume):
    folder, partial = tmp_path / "set", tmp_path / "set.partial"
    partial.mkdir()
    (partial / "finished").write_text("kept")  # what an interrupted render left
    seen = []
    render_once(folder, lambda out: seen.append(sorted(p.name for p in out.glob("*"))) or out.mkdir(exist_ok=True),
                resume=resume)
    assert seen == [["finished"] if resume else []]
    assert (folder / "finished").exists() == resume and (folder / ".complete").is_file()


def test_an_interrupted_synthetic_render_resumes(tmp_path, monkeypatch):
    """The DataModule's render, stopped after its first sequence, renders only the others the next time."""
    from dvo.render import jobs

    make, calls = jobs.make_sequence, []

    def counted(*args, **kwargs):
        calls.append(args[3])
        if len(calls) == 2 and interrupt:
            raise KeyboardInterrupt
        return make(*args, **kwargs)

    monkeypatch.setattr(jobs, "make_sequence", counted)
    monkeypatch.setattr(jobs.os, "cpu_count", lambda: 1)  # render in this process, where the patch is
    options = {"root": str(tmp_path / "synth"), "sequences": 3, "frames": 4, "image_size": [16, 32], "seq_len": 3,
               "cache_dir": None}
    interrupt = True
    with pytest.raises(KeyboardInterrupt):
        SyntheticDataModule(**options).prepare_data()
    calls.clear()
    interrupt = False
    dm = SyntheticDataModule(**options)
    dm.prepare_data()
    assert calls == [1, 2] and (dm.folder / ".complete").is_file() and len(dm.sequences("train")) == 2


def test_each_dataset_extends_the_shared_signature():
    """KITTI and TUM give their own options and take the rest from `VODataModule` (no restated signature); the
    parser of `dvo fit` still offers every option, and the old class paths are the same classes."""
    from jsonargparse import ArgumentParser

    from dvo.data import datamodules
    from dvo.data.modules import base, kitti, tum

    shared = [name for name in inspect.signature(base.VODataModule.__init__).parameters if name != "self"]
    for module, own in ((kitti.KittiDataModule, ["root", "camera"]), (tum.TumDataModule, ["root", "missing_gt"])):
        assert list(inspect.signature(module.__init__).parameters) == ["self", *own, "kwargs"]
        parser = ArgumentParser()
        parser.add_class_arguments(module, "data")
        assert [action.dest for action in parser._actions][2:] == [f"data.{name}" for name in [*own, *shared]]
    assert datamodules.KittiDataModule is kitti.KittiDataModule and datamodules.TumDataModule is tum.TumDataModule
