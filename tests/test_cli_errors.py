"""The CLI's error boundary: each mistake a user makes is one line in dvo's words, exit status 2, no traceback, no
usage text unless the arguments themselves do not parse (then the short usage line), nothing written
(docs/reliability.md lists every case)."""

import re
import shutil
from pathlib import Path

import pytest
import torch

from dvo.cli import main
from tests.data.kitti.data import write_kitti
from tests.data.tum.data import write_tum

NETWORK = "--model.init_args.network.init_args"


def _error(capsys: pytest.CaptureFixture[str], usage: bool = False) -> str:
    """The one error line of the command (after the short usage line when `usage`); asserts there is no other."""
    lines = [line for line in capsys.readouterr().err.strip().splitlines() if "Seed set" not in line]
    assert "Traceback" not in "\n".join(lines) and len(lines) == 1 + usage, lines
    if usage:
        assert lines[0].startswith("usage: dvo ") and len(lines[0]) < 100
    return lines[-1]


@pytest.mark.parametrize(("option", "value", "message"), [
    (f"{NETWORK}.width", "0", r"0\.0: must be a channel multiplier > 0"),
    (f"{NETWORK}.memory_size", "0", "0: must be a number of memory slots >= 1"),
    ("--trainer.max_steps", "-5", r"-5: must be a number of steps >= 0, or -1 for no limit"),
    ("--trainer.log_every_n_steps", "0", "0: must be a number of steps >= 1"),
    ("--data.init_args.seq_len", "1", "1: must be a window of at least 2 frames"),
])
def test_values_the_types_let_through_fail_before_the_model_is_built(tiny_fit_args, option, value, message,
                                                                      capsys) -> None:
    assert main(["fit", *tiny_fit_args, "--name", "bad", option, value]) == 2
    assert re.search(f"^dvo fit: error: {option} {message}", _error(capsys))
    assert not (Path(tiny_fit_args[tiny_fit_args.index("--runs_dir") + 1]) / "bad").exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="a machine with CUDA has a GPU accelerator")
def test_a_gpu_accelerator_without_cuda_is_one_line(tiny_fit_args, capsys) -> None:
    assert main(["fit", *tiny_fit_args, "--name", "bad", "--trainer.accelerator", "gpu"]) == 2
    assert "--trainer.accelerator gpu: " in _error(capsys)


@pytest.mark.parametrize(("text", "message"), [
    ("trainer: {max_steps: [1\n", r"bad\.yaml:2: invalid YAML at column 1: expected ',' or ']'"),
    ("trainer:\n  max_steps: !!python/object/apply:os.system [touch pwned]\n",
     r"bad\.yaml:2: invalid YAML at column 14: could not determine a constructor for the tag .*python/object/apply"),
    ("- a list\n", r"bad\.yaml: the top level must be a mapping of keys, not a list"),
])
def test_a_config_file_that_is_not_yaml_is_one_line_naming_it_without_usage(text, message, tmp_path, monkeypatch,
                                                                            capsys) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(text)
    assert main(["fit", "--config", "bad.yaml"]) == 2
    assert re.search(f"^dvo fit: error: {message}", _error(capsys))
    assert not (tmp_path / "pwned").exists()


def test_options_that_do_not_parse_get_the_short_usage_line(tiny_fit_args, capsys) -> None:
    assert main(["fit", *tiny_fit_args, "--trainer.max_stepz", "3"]) == 2
    assert "max_stepz" in _error(capsys, usage=True)


def test_a_refused_encoder_weights_file_is_one_line(tiny_fit_args, tmp_path, capsys) -> None:
    (tmp_path / "flownet.pth").write_bytes(b"not a checkpoint")
    assert main(["fit", *tiny_fit_args, "--name", "bad", f"{NETWORK}.encoder_weights",
                 str(tmp_path / "flownet.pth")]) == 2
    assert _error(capsys).startswith(f"dvo fit: error: {tmp_path}/flownet.pth: not a readable weights-only checkpoint")


@pytest.mark.skipif(torch.version.cuda is not None, reason="this torch has CUDA")
@pytest.mark.parametrize(("device", "message"), [
    ("cuda:0", r"--device cuda:0: this torch .* is built for the CPU only"),
    ("banana", "--device 'banana': not a torch device"),
])
def test_predict_seq_device_this_machine_lacks_is_one_line(tiny_run, device, message, tmp_path, capsys) -> None:
    write_kitti(tmp_path / "kitti", frames=3)
    assert main(["predict-seq", "--ckpt", str(tiny_run), "--dataset", "kitti", "--root", str(tmp_path / "kitti"),
                 "--sequences", "00", "--out", str(tmp_path / "out"), "--device", device]) == 2
    assert re.search(f"^dvo predict-seq: error: {message}", _error(capsys))
    assert not (tmp_path / "out").exists()


def _kitti_data(root: Path, frames: int, poses: bool = True) -> list[str]:
    """Data options of a KITTI DataModule on sequences 00 (train) and 01 (test) of `frames` frames under `root`."""
    for name in ("00", "01"):
        write_kitti(root, name, frames=frames, size=(32, 96), poses=poses or name == "01")
    return ["--data", "dvo.data.datamodules.KittiDataModule", "--data.init_args.root", str(root),
            "--data.init_args.train_sequences", '["00"]', "--data.init_args.val_sequences", '["01"]',
            "--data.init_args.test_sequences", '["01"]', "--data.init_args.image_size", "[32, 96]",
            "--data.init_args.cache_dir", "null", "--data.init_args.seq_len", "2"]


def _without_data(args: list[str]) -> list[str]:
    cut = [i for i, a in enumerate(args) if a.startswith("--data.")]
    return [a for i, a in enumerate(args) if i not in cut and i - 1 not in cut]


@pytest.mark.parametrize("command", ["fit", "test"])
def test_a_one_frame_training_split_is_one_line(tiny_fit_args, command, tmp_path, capsys) -> None:
    args = [*_without_data(tiny_fit_args), *_kitti_data(tmp_path / "kitti", frames=1), "--name", "one"]
    assert main([command, *args]) == 2
    assert re.search(r"need at least two relative poses in the training split \(00: 1 frame\)", _error(capsys))


def test_test_of_an_untrained_network_needs_poses_in_the_training_split(tiny_fit_args, tmp_path, capsys) -> None:
    args = [*_without_data(tiny_fit_args), *_kitti_data(tmp_path / "kitti", frames=4, poses=False), "--name", "np"]
    assert main(["test", *args]) == 2
    assert "the training split (00) has no poses" in _error(capsys)


def test_test_of_a_checkpoint_needs_only_the_test_split(tiny_run, tiny_fit_args, tmp_path) -> None:
    """The training sequence is not on disk at all: the checkpoint holds the statistics it would serve."""
    args = [*_without_data(tiny_fit_args), *_kitti_data(tmp_path / "kitti", frames=8)]
    shutil.rmtree(tmp_path / "kitti" / "sequences" / "00")
    assert main(["test", *args, "--name", "ck", "--ckpt_path", str(tiny_run / "checkpoints" / "last.ckpt")]) == 0


def test_predict_seq_tum_without_a_frame_in_time_of_the_ground_truth_is_one_line(tiny_run, tmp_path, capsys) -> None:
    folder = write_tum(tmp_path / "tum")
    lines = (folder / "groundtruth.txt").read_text().splitlines()
    shifted = [f"{float(f.split()[0]) + 1000:.6f} {' '.join(f.split()[1:])}" if not f.startswith("#") else f
               for f in lines]
    (folder / "groundtruth.txt").write_text("\n".join(shifted) + "\n")
    assert main(["predict-seq", "--ckpt", str(tiny_run / "checkpoints" / "last.ckpt"), "--dataset", "tum",
                 "--root", str(tmp_path / "tum"), "--sequences", folder.name, "--out", str(tmp_path / "out"),
                 "--device", "cpu"]) == 2
    assert re.search(r"rgb\.txt: 8 of 8 frames have no ground truth .*: none is left", _error(capsys))


IMAGE_0 = ["--camera", "image_0"]
PASS_THE_ROOT = r"KITTI sequence 06 is missing; .* pass the folder that holds sequences/ and poses/"


@pytest.mark.parametrize(("where", "camera", "message"), [
    ("dataset", [], r"06/image_2: sequence 06 has no camera folder image_2; it has image_0 \(choose one with --camera"),
    ("dataset/sequences", IMAGE_0, rf"sequences/sequences/06: {PASS_THE_ROOT} \(.*kitti/dataset\?\)"),
    ("", IMAGE_0, rf"kitti/sequences/06: {PASS_THE_ROOT} \(.*kitti/dataset\?\)"),
])
def test_predict_seq_on_a_kitti_root_one_level_off_or_a_camera_it_lacks(tiny_run, shared_data, where, camera,
                                                                         message, tmp_path, capsys) -> None:
    """The real sample has only image_0 (the default camera is image_2), and its root is kitti/dataset: a camera it
    lacks names those it has, a root one level off the folder to pass."""
    sample = shared_data / "kitti"  # read in place
    if not (sample / "dataset" / "sequences" / "06" / "image_0").is_dir():
        pytest.skip(f"the real KITTI sample (sequence 06, image_0) is not under {sample}")
    root = sample / where
    ckpt = tiny_run / "checkpoints" / "last.ckpt"
    assert main(["predict-seq", "--ckpt", str(ckpt), "--dataset", "kitti", "--root", str(root), "--sequences", "06",
                 *camera, "--out", str(tmp_path / "out"), "--device", "cpu"]) == 2
    error = _error(capsys)
    assert re.search(message, error), error
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--frames", "1"], "argument --frames: a sequence needs at least 2 frames"),
    (["--size", "-32x64"], "argument --size: '-32x64': the height and the width must be at least 1 pixel"),
    (["--size", "0x64"], "argument --size: '0x64': the height and the width must be at least 1 pixel"),
    (["--size", "32by64"], "argument --size: '32by64': a size is HxW, two whole numbers of pixels"),
    (["--seed", "-1"], "argument --seed: must be an integer >= 0, got -1"),
])
def test_synth_options_that_cannot_make_a_dataset_say_why(args, message, tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["synth", "--out", str(tmp_path / "out"), *args])
    assert stop.value.code == 2 and capsys.readouterr().err.strip().splitlines()[-1].startswith(
        f"dvo synth: error: {message}")
    assert not (tmp_path / "out").exists()


def test_synth_that_would_write_one_frame_a_sequence_is_refused(tmp_path, capsys) -> None:
    assert main(["synth", "--out", str(tmp_path / "out"), "--frames", "3", "--render-step", "3"]) == 2
    assert _error(capsys).endswith("--frames 3 --render-step 3 writes 1 frame a sequence: it needs at least 2")
