"""`dvo export --precision`: the fp32, bf16 and int8 programs of a tiny trained network (`tiny_run`) predict
whole sequences through `dvo predict-seq --ckpt PROGRAM` within each precision's tolerance of the checkpoint;
int8 states its calibration data; refusals are one line; an int8 trajectory is scored by `dvo evaluate`."""

import json
from pathlib import Path

import numpy as np
import pytest

from dvo.cli import main as dvo
from dvo.errors import ConfigError
from dvo.export import ExportMetadata, load_exported
from dvo.export import precision as precision_module
from dvo.export.checkpoint import split_readers
from dvo.export.quantize import layer_of
from dvo.inference import load_network
from dvo.trajectory import read_kitti

PROGRAMS = {"fp32": "vo-fp32.onnx", "bf16": "vo-bf16.pt2", "int8": "vo-int8.onnx"}  # fp32 .pt2: test_export.py
FORMAT = {".onnx": "onnx", ".pt2": "torch-export"}
# largest |pose - checkpoint's| over the sequence (metres, rotation entries): an absolute part and a part of the
# path length; float32: its rounding (as tests/test_export.py); bf16 and int8 on the tiny network, measured 5e-7
# of the 209 m path
TOLERANCE = {"fp32": (1e-5, 1e-6), "bf16": (1e-5, 1e-4), "int8": (1e-5, 1e-4)}
WINDOWS = 4  # calibration windows of int8
SEQUENCE = "02"  # the tiny data's held-out sequence
FLOAT_LAYERS = ["network.encoder.conv1"]  # int8's convolutions kept float32 (by default none)


@pytest.fixture(scope="module")
def programs(tiny_run: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("programs")
    paths = {name: out / file for name, file in PROGRAMS.items()}
    with pytest.MonkeyPatch.context() as patch:  # this CPU as one with AVX512_BF16 (oneDNN emulates it here)
        patch.setattr(precision_module, "cpu_flags", lambda: {"avx512_bf16"})
        for name, path in paths.items():
            argv = ["export", "--ckpt", str(tiny_run), "--format", FORMAT[path.suffix], "--out", str(path),
                    "--precision", name, "--calibration-windows", str(WINDOWS)]
            assert dvo(argv + (["--float-layers", *FLOAT_LAYERS] if name == "int8" else [])) == 0
    return paths


def _predict(ckpt: Path, root: Path, out: Path, *extra: str) -> list[str]:
    return ["predict-seq", "--ckpt", str(ckpt), "--dataset", "kitti", "--root", str(root), "--sequences", SEQUENCE,
            "--out", str(out), *extra]


@pytest.fixture(scope="module")
def data_root(tiny_synthetic: dict[str, str]) -> Path:
    return next(Path(tiny_synthetic["root"]).glob("kitti-car-*"))  # the rendered dataset


@pytest.fixture(scope="module")
def predicted(tiny_run: Path, programs: dict[str, Path], data_root: Path,
              tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """`dvo predict-seq`'s output folder of the checkpoint (`ckpt`) and of each program."""
    out = tmp_path_factory.mktemp("predicted")
    folders = {"ckpt": out / "ckpt"} | {name: out / name for name in programs}
    assert dvo(_predict(tiny_run / "checkpoints" / "last.ckpt", data_root, folders["ckpt"])) == 0
    for name, path in programs.items():
        assert dvo(_predict(path, data_root, folders[name])) == 0
    return folders


@pytest.mark.parametrize("name", PROGRAMS)
def test_each_precision_predicts_the_sequence_as_the_checkpoint(name: str, predicted: dict[str, Path]) -> None:
    reference = read_kitti(predicted["ckpt"] / f"{SEQUENCE}.txt").poses.numpy()
    poses = read_kitti(predicted[name] / f"{SEQUENCE}.txt").poses.numpy()
    length = np.linalg.norm(np.diff(reference[:, :3, 3], axis=0), axis=1).sum()
    absolute, relative = TOLERANCE[name]
    assert poses.shape == reference.shape and length > 100
    assert np.abs(poses - reference).max() <= absolute + relative * length
    summary = json.loads((predicted[name] / f"{SEQUENCE}.json").read_text())
    assert summary["frames"] == len(reference) and summary["fps"] > 0  # the same files as the checkpoint's


def test_an_int8_trajectory_is_scored_by_dvo_evaluate(predicted: dict[str, Path], data_root: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    capsys.readouterr()
    assert dvo(["evaluate", "--gt", str(data_root / "poses" / f"{SEQUENCE}.txt"),
                "--est", str(predicted["int8"] / f"{SEQUENCE}.txt"), "--format", "kitti"]) == 0
    assert "t_rel" in capsys.readouterr().out


def test_the_records_state_precision_calibration_and_camera(programs: dict[str, Path], tiny_run: Path) -> None:
    camera = load_network(tiny_run / "checkpoints" / "last.ckpt").camera
    assert camera is not None
    for name, path in programs.items():
        metadata = load_exported(path).metadata
        assert metadata.precision == name
        np.testing.assert_allclose(metadata.camera["K"], camera.K, rtol=1e-6)  # type: ignore[index]
        assert (metadata.calibration is None) == (name != "int8")
    calibration = load_exported(programs["int8"]).metadata.calibration
    assert calibration is not None
    assert calibration["split"] == "train" and calibration["data"].endswith("SyntheticDataModule")
    assert calibration["windows"] == WINDOWS and calibration["frames"] == WINDOWS * 5
    assert (calibration["method"], calibration["percentile"]) == ("Percentile", 99.9)  # the default ranges
    assert set(calibration["sequences"]) <= {"00", "01"}  # the training split; 02 is held out
    assert calibration["float_layers"] == FLOAT_LAYERS


def test_int8_keeps_the_float_layers_in_float32(programs: dict[str, Path]) -> None:
    import onnx

    graph = onnx.load(str(programs["int8"])).graph
    floats = {i.name for i in graph.initializer if i.data_type == onnx.TensorProto.FLOAT}
    convs = [node for node in graph.node if node.op_type == "Conv"]
    kept = {layer_of(node.input[1]) for node in convs if node.input[1] in floats}  # a float weight, not dequantised
    assert kept == {"network.encoder.conv1.0"} and len(convs) > len(kept)


def test_an_int8_export_prints_its_one_line(tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """The calibrators' progress (ONNX Runtime prints "Collecting tensor data ...") does not reach the console."""
    capsys.readouterr()
    out = tmp_path / "vo-int8.onnx"
    assert dvo(["export", "--ckpt", str(tiny_run), "--format", "onnx", "--out", str(out), "--precision", "int8",
                "--calibration-windows", "1"]) == 0
    printed = capsys.readouterr()
    assert printed.out.splitlines() == [printed.out.strip()] and printed.out.startswith(f"{out}: onnx int8")
    assert printed.err == ""


def test_layer_names_of_the_optimised_graph() -> None:
    assert layer_of("ConvBnFusion_W_network.refining.fuse.0.0.weight_token_4") == "network.refining.fuse.0.0"
    assert layer_of("network.tracking.U.gates.weight") == "network.tracking.U.gates"


def test_calibration_reads_the_training_split_where_data_root_says(tiny_run: Path, data_root: Path,
                                                                  tmp_path: Path) -> None:
    network = load_network(tiny_run / "checkpoints" / "last.ckpt")
    network.config["data"]["init_args"]["root"] = str(tmp_path / "moved")  # as a weights file used elsewhere
    with pytest.raises(ConfigError, match="pass --data-root, the folder that holds it"):
        split_readers(network, "train")
    for root in (data_root.parent, data_root):  # the data root, or the rendered dataset's own folder
        readers, source = split_readers(network, "train", root=root)
        assert [r.name for r in readers] == ["00", "01"] and source["root"] == str(data_root.parent)


def test_records_of_files_before_precisions_read_as_fp32() -> None:
    old = {"format_version": 1, "image_size": [32, 96], "window": 5, "stride": 4, "mode": "full",
           "thresholds": [0.03, 2.5], "source": "x.ckpt", "dvo_version": "0"}
    metadata = ExportMetadata.from_json(json.dumps(old), "old.onnx")
    assert (metadata.precision, metadata.calibration, metadata.camera) == ("fp32", None, None)


def _one_line_error(argv: list[str], message: str, capsys: pytest.CaptureFixture) -> None:
    capsys.readouterr()
    assert dvo(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dvo {argv[0]}: error: ") and message in err and err.count("\n") == 1, err


def test_refused_precisions_are_one_line(tiny_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture) -> None:
    def export(fmt: str, precision: str, file: str) -> list[str]:
        return ["export", "--ckpt", str(tiny_run), "--format", fmt, "--precision", precision,
                "--out", str(tmp_path / file)]

    monkeypatch.setattr(precision_module, "cpu_flags", lambda: {"avx512f", "avx512_vnni"})  # no bfloat16
    _one_line_error(export("torch-export", "bf16", "x.pt2"), "this CPU has no native bfloat16 arithmetic", capsys)
    _one_line_error(export("onnx", "bf16", "x.onnx"), "bf16 is written as --format torch-export, not onnx", capsys)
    _one_line_error(export("torch-export", "int8", "x.pt2"), "int8 is written as --format onnx", capsys)
    _one_line_error([*export("onnx", "fp32", "x.onnx"), "--data-root", str(tmp_path)],
                    "--data-root is read by --precision int8, not fp32", capsys)
    _one_line_error([*export("onnx", "int8", "x.onnx"), "--data-root", str(tmp_path / "none")],
                    "no such folder", capsys)
    _one_line_error([*export("onnx", "fp32", "x.onnx"), "--calibration-method", "minmax"],
                    "--calibration-method is read by --precision int8, not fp32", capsys)
    _one_line_error([*export("onnx", "int8", "x.onnx"), "--float-layers", "network.nothing"],
                    "--float-layers network.nothing: no convolution of the network", capsys)
    assert not list(tmp_path.iterdir())


def test_predict_seq_refuses_what_a_program_cannot_do(programs: dict[str, Path], data_root: Path, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    program = programs["int8"]
    cases = [(["--seq-len", "3"], "runs windows of 5 frames"), (["--size", "64x192"], "takes frames of 32x96"),
             (["--config", str(tmp_path / "c.yaml")], "--config is for checkpoints"),
             (["--save-attention"], "outputs poses only")]
    for extra, message in cases:
        _one_line_error(_predict(program, data_root, tmp_path / "out", *extra), message, capsys)
