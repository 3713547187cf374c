"""Prediction: the StreamingVO window hook, `dvo predict` with TrajectoryWriter, `dvo predict-seq` on synthetic
and real KITTI 06 / TUM fr1/rpy frames, files the metrics read back."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from dvo.attention import AttentionRecord
from dvo.cli import main as dvo
from dvo.errors import DataError
from dvo.evaluation import evaluate_kitti, evaluate_tum
from dvo.inference import load_module, run_config
from dvo.lit.prediction import TrajectoryWriter
from dvo.model import AdaptiveMemoryVO, StreamingVO
from dvo.trajectory import Trajectory, file_format, read_kitti, read_tum


@pytest.fixture(scope="module")
def run(tiny_run: Path) -> Path:
    return tiny_run


def test_window_hook_sees_every_window_once() -> None:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(width=1 / 16, theta_trans=0.0)
    seen = []
    stream = StreamingVO(model, window=4, on_window=lambda a, new, out: seen.append((a, new, out.alpha.shape)))
    poses = stream.run(torch.rand(12, 3, 64, 64))
    assert len(poses) == 12
    assert [a for a, _, _ in seen] == [0, 3, 6, 8]  # the last: flush over the last 4 frames
    assert [f for _, new, _ in seen for f in new] == list(range(12))
    assert all(shape == (1, 3, 11) for _, _, shape in seen)


def test_load_module_rebuilds_the_network_from_the_run_config(run: Path) -> None:
    module = load_module(run / "checkpoints" / "last.ckpt")
    state = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    torch.testing.assert_close(module.state_dict()["network.encoder.conv1.0.weight"],
                               state["network.encoder.conv1.0.weight"])
    assert module.eval_seq_len == 5  # the training windows' length, from config.yaml
    with pytest.raises(DataError, match="checkpoint not found"):
        load_module(run / "nothing.ckpt")


def test_lightning_predict_writes_one_file_per_sequence(run: Path, tiny_synthetic: dict[str, str],
                                                         tmp_path: Path) -> None:
    args = ["predict", "--config", str(run / "config.yaml"), "--ckpt_path", str(run / "checkpoints" / "last.ckpt"),
            "--trainer.callbacks+=dvo.lit.prediction.TrajectoryWriter", "--trainer.callbacks.out_dir",
            str(tmp_path), "--trainer.callbacks.format", "tum"]
    assert dvo(args) == 0
    files = sorted(tmp_path.glob("*.txt"))
    assert [f.stem for f in files] == ["02"]  # the held-out sequence of 3
    trajectory = read_tum(files[0])
    assert len(trajectory) == int(tiny_synthetic["frames"])
    torch.testing.assert_close(trajectory.poses[0], torch.eye(4, dtype=torch.float64))


def test_trajectory_writer_rejects_unknown_formats() -> None:
    with pytest.raises(Exception, match="format must be one of"):
        TrajectoryWriter(format="csv")
    assert file_format("auto", "tum") == "tum" and file_format("kitti", "tum") == "kitti"


def test_predict_seq_on_synthetic_with_attention(run: Path, tiny_synthetic: dict[str, str], tmp_path: Path) -> None:
    root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))  # the fixture's set, not another test's
    argv = ["--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "kitti", "--root", str(root),
            "--sequences", "02", "--out", str(tmp_path), "--chunk", "7", "--save-attention"]
    assert dvo(["predict-seq", *argv]) == 0
    frames = int(tiny_synthetic["frames"])
    assert len(read_kitti(tmp_path / "02.txt")) == frames
    summary = json.loads((tmp_path / "02.json").read_text())
    assert summary["frames"] == frames and summary["fps"] > 0
    record = AttentionRecord.load(tmp_path / "02_attention.npz")
    slots = 5  # the demo preset's memory_size
    assert record.alpha.shape == (frames, slots) and record.beta.shape[:2] == (frames, slots)
    assert np.isnan(record.alpha[0]).all() and np.isfinite(record.alpha[1:]).any(axis=1).all()
    filled = record.slot_frame[1:] >= 0
    np.testing.assert_allclose(np.where(filled, record.alpha[1:], 0).sum(1), 1, atol=1e-5)  # a softmax per frame


def _kitti_06(shared_data: Path, out: Path, run: Path) -> tuple[Trajectory, Trajectory]:
    root = shared_data / "kitti" / "dataset"
    argv = ["--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "kitti", "--root", str(root),
            "--sequences", "06", "--camera", "image_0", "--size", "64x192", "--out", str(out)]
    assert dvo(["predict-seq", *argv]) == 0
    return read_kitti(root / "poses" / "06.txt"), read_kitti(out / "06.txt")


def test_real_kitti_06_end_to_end(shared_data: Path, run: Path, tmp_path: Path) -> None:
    gt, est = _kitti_06(shared_data, tmp_path, run)
    assert len(est) == len(gt) == 51
    metrics = evaluate_kitti(gt, est)
    assert np.isfinite(metrics["ate"])  # 51 frames are shorter than the 100 m segments of t_rel


def test_real_kitti_without_ground_truth(shared_data: Path, run: Path, tmp_path: Path) -> None:
    """A sequence without poses/NN.txt (KITTI 11-21): a tree with only the frames."""
    root = tmp_path / "kitti"
    (root / "sequences").mkdir(parents=True)
    (root / "sequences" / "11").symlink_to(shared_data / "kitti" / "dataset" / "sequences" / "06")
    argv = ["--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "kitti", "--root", str(root),
            "--sequences", "11", "--camera", "image_0", "--out", str(tmp_path / "out")]
    assert dvo(["predict-seq", *argv]) == 0
    assert len(read_kitti(tmp_path / "out" / "11.txt")) == 51


def test_real_tum_rpy_end_to_end(shared_data: Path, run: Path, tmp_path: Path) -> None:
    from dvo.data.tum import read_sequence

    name = "rgbd_dataset_freiburg1_rpy"
    argv = ["--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "tum", "--root",
            str(shared_data / "tum"), "--sequences", name, "--size", "64x64", "--out", str(tmp_path)]
    assert dvo(["predict-seq", *argv]) == 0
    est = read_tum(tmp_path / f"{name}.txt")
    sequence = read_sequence(shared_data / "tum" / name)
    np.testing.assert_array_equal(est.timestamps.numpy(), sequence.timestamps)  # the frames' own stamps
    gt = read_tum(shared_data / "tum" / name / "groundtruth.txt")
    metrics = evaluate_tum(gt, est)
    assert metrics["n_positions"] == len(sequence) and np.isfinite(metrics["rpe_trans"])


def test_predict_seq_refuses_a_window_shorter_than_two_frames(run: Path, tiny_synthetic: dict[str, str], tmp_path,
                                                             capsys) -> None:
    from dvo.cli import main

    root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))  # the fixture's set, not another test's
    argv = ["predict-seq", "--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "kitti", "--root", str(root),
            "--sequences", "02", "--out", str(tmp_path / "out"), "--seq-len", "0"]
    assert main(argv) == 2
    assert "--seq-len must be at least 2" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_run_rebuilds_after_the_weights_it_started_from_have_moved(run: Path, tmp_path: Path) -> None:
    """`encoder_weights` (stage 0) and `init_from` (a previous stage) are not read: the checkpoint has the weights."""
    config = yaml.safe_load((run / "config.yaml").read_text())
    config["model"]["init_args"]["network"]["init_args"]["encoder_weights"] = str(tmp_path / "moved" / "flow.ckpt")
    config["model"]["init_args"]["init_from"] = str(tmp_path / "moved" / "stage1")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    module = load_module(run / "checkpoints" / "last.ckpt", tmp_path / "config.yaml")
    state = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    torch.testing.assert_close(module.network.encoder.conv1[0].weight, state["network.encoder.conv1.0.weight"])


def test_a_preset_composed_of_parts_rebuilds_the_run(run: Path, tmp_path: Path) -> None:
    """`--config` may be a preset that names its sections' files (`model: parts/model.yaml`), as conf/ does."""
    from dvo.errors import DataError

    config = yaml.safe_load((run / "config.yaml").read_text())
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "model.yaml").write_text(yaml.safe_dump(config["model"]))
    (tmp_path / "preset.yaml").write_text(yaml.safe_dump({**config, "model": "parts/model.yaml"}))
    ckpt = run / "checkpoints" / "last.ckpt"
    module = load_module(ckpt, tmp_path / "preset.yaml")
    assert module.network.encoder.conv1[0].weight.shape == load_module(ckpt).network.encoder.conv1[0].weight.shape
    assert run_config(ckpt, tmp_path / "preset.yaml") == run_config(ckpt)
    (tmp_path / "parts" / "model.yaml").unlink()
    with pytest.raises(DataError, match=r"preset.yaml: its `model` part parts/model.yaml is missing"):
        load_module(ckpt, tmp_path / "preset.yaml")


def test_a_config_that_does_not_match_the_checkpoint_is_a_one_line_error(run: Path, tiny_synthetic: dict[str, str],
                                                                       tmp_path: Path, capsys) -> None:
    from dvo.cli import main

    config = yaml.safe_load((run / "config.yaml").read_text())
    config["model"]["init_args"]["network"]["init_args"]["width"] = 0.125  # trained at 1/16
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))  # the fixture's set, not another test's
    argv = ["predict-seq", "--ckpt", str(run / "checkpoints" / "last.ckpt"), "--config", str(tmp_path / "config.yaml"),
            "--dataset", "kitti", "--root", str(root), "--sequences", "02", "--out", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "the weights do not fit the network of" in err and "encoder.conv1.0.weight" in err
    assert not (tmp_path / "out").exists()
