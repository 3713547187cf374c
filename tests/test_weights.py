"""Self-contained weights files (`dvo weights pack`, `dvo.weights`): weights-only loading, no run folder needed,
the same predictions as the run's checkpoint, the network's camera."""

import hashlib
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from dvo.checkpoint import WEIGHTS_KEYS, CheckpointError, atomic_torch_save
from dvo.cli import main as dvo
from dvo.inference import load_network, load_run, run_config, trained_camera, without_initial_weights
from dvo.render import default_intrinsics
from dvo.trajectory import read_kitti


@pytest.fixture(scope="module")
def packed(tiny_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny run's last.ckpt packed by `dvo weights pack`, alone in an empty folder."""
    out = tmp_path_factory.mktemp("alone") / "tiny.ckpt"
    assert dvo(["weights", "pack", "--ckpt", str(tiny_run / "checkpoints" / "last.ckpt"), "--out", str(out)]) == 0
    return out


def test_pack_prints_the_size_and_sha256(tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "weights" / "w.ckpt"
    assert dvo(["weights", "pack", "--ckpt", str(tiny_run), "--out", str(out)]) == 0  # a run folder: its last.ckpt
    printed = capsys.readouterr().out
    sha = hashlib.sha256(out.read_bytes()).hexdigest()
    assert re.search(rf"{re.escape(str(out))}: [\d.]+ MB \({out.stat().st_size} bytes\), sha256 {sha}", printed)
    assert [p.name for p in out.parent.iterdir()] == ["w.ckpt"]  # no temporary file left


def test_the_file_loads_weights_only_and_is_smaller_than_the_checkpoint(packed: Path, tiny_run: Path) -> None:
    ckpt = tiny_run / "checkpoints" / "last.ckpt"
    weights = torch.load(packed, weights_only=True)
    assert sorted(weights) == sorted(WEIGHTS_KEYS)
    assert not {"optimizer_states", "callbacks", "loops", "lr_schedulers"} & set(weights)
    state = torch.load(ckpt, weights_only=True)
    assert weights["state_dict"].keys() == state["state_dict"].keys()
    for key, tensor in weights["state_dict"].items():
        assert tensor.dtype == torch.float32 or not tensor.is_floating_point(), key
        torch.testing.assert_close(tensor, state["state_dict"][key].to(tensor.dtype))
    assert weights["config"] == without_initial_weights(run_config(ckpt))
    assert weights["provenance"]["global_step"] == state["global_step"] == 3
    assert {"dvo_version", "created", "source"} <= set(weights["provenance"])
    assert packed.stat().st_size < ckpt.stat().st_size


def test_the_network_camera_is_the_renderers(packed: Path, tiny_run: Path) -> None:
    """The tiny run trained on rendered KITTI-layout frames at 32x96: the renderer's camera, stored in the file."""
    camera = load_network(packed).camera
    assert camera is not None and camera.size == (32, 96)
    np.testing.assert_allclose(camera.K, default_intrinsics((32, 96), 0.577))
    run = load_network(tiny_run / "checkpoints" / "last.ckpt").camera
    assert run is not None and np.array_equal(run.K, camera.K)


def test_trained_camera_of_other_data() -> None:
    synthetic = {"class_path": "dvo.data.datamodules.SyntheticDataModule"}
    handheld = trained_camera({"data": {**synthetic, "init_args": {"motion": "handheld", "image_size": [48, 64]}}})
    assert handheld is not None and handheld.size == (48, 64) and handheld.K[0, 0] == pytest.approx(0.82 * 64)
    default = trained_camera({"data": synthetic})  # the datamodule's defaults: car motion, 64x192
    assert default is not None and default.size == (64, 192) and default.K[0, 0] == pytest.approx(0.577 * 192)
    assert trained_camera({"data": {"class_path": "dvo.data.datamodules.KittiDataModule"}}) is None  # real cameras


def test_predicting_from_the_file_alone_equals_predicting_from_the_run(packed: Path, tiny_run: Path,
                                                                       tiny_synthetic: dict[str, str],
                                                                       tmp_path: Path) -> None:
    assert not (packed.parent / "config.yaml").exists() and not (packed.parent.parent / "config.yaml").exists()
    root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))
    outputs = {}
    for name, ckpt in (("run", tiny_run / "checkpoints" / "last.ckpt"), ("file", packed)):
        argv = ["predict-seq", "--ckpt", str(ckpt), "--dataset", "kitti", "--root", str(root), "--sequences", "02",
                "--out", str(tmp_path / name)]
        assert dvo(argv) == 0
        outputs[name] = read_kitti(tmp_path / name / "02.txt").poses
    torch.testing.assert_close(outputs["file"], outputs["run"], rtol=0, atol=0)
    module, config = load_run(packed)  # the callers of load_run (dvo export, the scripts) read it alike
    assert module.eval_seq_len == 5 and "model" in config


def test_weights_file_errors_are_one_line(packed: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["predict-seq", "--ckpt", str(packed), "--config", str(tmp_path / "c.yaml"), "--dataset", "kitti",
            "--root", str(tmp_path), "--sequences", "02", "--out", str(tmp_path / "out")]
    assert dvo(argv) == 2
    assert "a weights file holds its run configuration" in capsys.readouterr().err
    weights = torch.load(packed, weights_only=True)
    atomic_torch_save({**weights, "version": 99}, tmp_path / "newer.ckpt")
    with pytest.raises(CheckpointError, match=r"newer\.ckpt: weights file of version 99"):
        load_network(tmp_path / "newer.ckpt")
    atomic_torch_save({k: v for k, v in weights.items() if k != "camera"}, tmp_path / "part.ckpt")
    with pytest.raises(CheckpointError, match=r"part\.ckpt: incomplete weights file: no camera"):
        load_network(tmp_path / "part.ckpt")
    shutil.copy(packed, tmp_path / "w.ckpt")
    assert dvo(["weights", "pack", "--ckpt", str(tmp_path / "w.ckpt"), "--out", str(tmp_path / "again.ckpt")]) == 2
    assert "not a dvo checkpoint" in capsys.readouterr().err  # a weights file is packed already
