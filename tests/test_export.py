"""`dvo export`: the window step as torch.export (.pt2) and ONNX programs; `run_exported` reproduces
`dvo predict-seq` on the real KITTI 06 frames; the files' records and the errors."""

import json
import subprocess
import sys
from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
import yaml

from dvo.cli import main as dvo
from dvo.data.select import read
from dvo.data.sequence import SequenceReader
from dvo.errors import DataError
from dvo.export import ExportMetadata, load_exported, run_exported
from dvo.export.metadata import METADATA_KEY
from dvo.export.program import ExportFormat, WindowStep, write_program
from dvo.inference import instantiate
from dvo.model import AdaptiveMemoryVO, StreamingVO
from dvo.trajectory import read_kitti

H, W, T = 64, 192, 5
NETWORK = {"mode": "full", "width": 1 / 16, "batch_norm": True, "head_norm": "batch", "refining_output": "residual",
           "memory_size": 3, "theta_rot": 0.03, "theta_trans": 2.5, "head_grid": [2, 3]}
FORMATS = {"torch-export": ".pt2", "onnx": ".onnx"}
TOLERANCE = 1e-5  # absolute, metres and rotation-matrix entries
FLOAT32_DRIFT = 1e-6  # relative: float32 rounding of poses composed over a trajectory tens of metres long


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run directory as `dvo fit` leaves it (config.yaml, checkpoints/last.ckpt) of a freshly initialised tiny
    network whose target statistics move it about 0.9 m forward per frame (the memory stores every third state)."""
    run = tmp_path_factory.mktemp("run")
    network = {"class_path": "dvo.model.network.AdaptiveMemoryVO", "init_args": NETWORK}
    raw = {"model": {"class_path": "dvo.lit.vo_module.VOModule",
                     "init_args": {"network": network, "loss": "standardized"}},
           "data": {"class_path": "dvo.data.datamodules.SyntheticDataModule",
                    "init_args": {"image_size": [H, W], "seq_len": T}}}
    (run / "config.yaml").write_text(yaml.safe_dump(raw))
    torch.manual_seed(0)
    module = instantiate(raw, "model", L.LightningModule)
    stats = module.network.stats
    stats.rel_mean.copy_(torch.tensor([0.01, -0.02, 0.9, 0.002, 0.01, -0.001]))
    stats.rel_std.copy_(torch.tensor([0.05, 0.02, 0.3, 0.004, 0.02, 0.003]))
    stats.fitted.fill_(True)
    (run / "checkpoints").mkdir()
    torch.save({"state_dict": module.state_dict(), "global_step": 0, "pytorch-lightning_version": L.__version__},
               run / "checkpoints" / "last.ckpt")
    return run


@pytest.fixture(scope="module")
def exported(run: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Both exports of the run, through `dvo export`."""
    out = tmp_path_factory.mktemp("exported")
    paths = {}
    for fmt, suffix in FORMATS.items():
        paths[fmt] = out / f"vo{suffix}"
        assert dvo(["export", "--ckpt", str(run), "--format", fmt, "--out", str(paths[fmt])]) == 0
    return paths


@pytest.fixture(scope="module")
def kitti_06(shared_data: Path) -> SequenceReader:
    return SequenceReader(read("kitti", shared_data / "kitti" / "dataset", "06", "image_0"), (H, W))


@pytest.fixture(scope="module")
def predicted(run: Path, shared_data: Path, tmp_path_factory: pytest.TempPathFactory) -> np.ndarray:
    """`dvo predict-seq`'s poses of KITTI 06 (51 frames) at 64x192, eager, read back from its file."""
    out = tmp_path_factory.mktemp("predicted")
    argv = ["predict-seq", "--ckpt", str(run / "checkpoints" / "last.ckpt"), "--dataset", "kitti", "--root",
            str(shared_data / "kitti" / "dataset"), "--sequences", "06", "--camera", "image_0", "--size", f"{H}x{W}",
            "--framing", "resize", "--out", str(out)]  # the frames of `kitti_06`, resized
    assert dvo(argv) == 0
    return read_kitti(out / "06.txt").poses.numpy()


@pytest.mark.parametrize("fmt", FORMATS)
def test_exported_programs_reproduce_predict_seq_on_real_kitti_06(fmt: str, exported: dict[str, Path],
                                                                 kitti_06: SequenceReader,
                                                                 predicted: np.ndarray) -> None:
    frames = kitti_06.frames(range(len(kitti_06))).numpy()  # (51, 3, 64, 192) uint8, as predict-seq reads them
    poses = run_exported(exported[fmt], frames)
    assert poses.shape == predicted.shape == (51, 4, 4)
    np.testing.assert_allclose(poses, predicted, rtol=FLOAT32_DRIFT, atol=TOLERANCE)  # measured: 1e-6, 8e-6 m at 43 m
    assert np.linalg.norm(predicted[-1, :3, 3]) > 10  # the statistics (metres) travel inside the program


def test_the_files_declare_their_contract(exported: dict[str, Path], run: Path) -> None:
    import onnx

    for path in exported.values():
        metadata = load_exported(path).metadata
        assert (metadata.image_size, metadata.window, metadata.stride, metadata.mode) == ((H, W), T, T - 1, "full")
        assert metadata.format_version == 1 and metadata.thresholds == (0.03, 2.5)
        assert metadata.source == str(run / "checkpoints" / "last.ckpt")
    model = onnx.load(exported["onnx"])
    assert max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")) >= 17
    assert sorted(p.name for p in exported["onnx"].parent.iterdir()) == ["vo.onnx", "vo.pt2"]  # no external data
    assert [i.name for i in model.graph.input] == ["frames"] and [o.name for o in model.graph.output] == ["poses"]


@pytest.mark.parametrize("mode", ["tracking", "full"])
def test_the_driver_chains_windows_as_streaming_vo(mode: str, tmp_path: Path) -> None:
    """Random frames, a window of 4 over 11 frames: windows at 0, 3, 6 and the flush window at 7."""
    torch.manual_seed(0)
    network = AdaptiveMemoryVO(mode=mode, width=1 / 16, theta_trans=0.0).eval()
    network.stats.rel_mean[2] = 1.0
    metadata = ExportMetadata(1, (64, 64), 4, 3, mode, (0.005, 0.0), "random", "test")
    path = write_program(WindowStep(network, metadata.thresholds), metadata, tmp_path / "vo.pt2",
                         ExportFormat.TORCH_EXPORT)
    frames = torch.randint(0, 256, (11, 3, 64, 64), dtype=torch.uint8)
    eager = StreamingVO(network, window=4, thresholds=metadata.thresholds).run(frames.float() / 255)
    np.testing.assert_allclose(run_exported(path, frames.numpy()), eager.double().numpy(), rtol=0, atol=TOLERANCE)


def test_the_onnx_driver_imports_neither_torch_nor_lightning(exported: dict[str, Path]) -> None:
    code = ("import sys, numpy as np; from dvo.export import run_exported; "
            f"frames = np.zeros((7, 3, {H}, {W}), np.uint8); poses = run_exported(sys.argv[1], frames); "
            "assert poses.shape == (7, 4, 4), poses.shape; "
            "assert not {'torch', 'lightning'} & set(sys.modules), 'imported torch or lightning'")
    subprocess.run([sys.executable, "-c", code, str(exported["onnx"])], check=True)


def test_frames_of_another_size_or_type_are_a_clear_error(exported: dict[str, Path]) -> None:
    for path in exported.values():
        with pytest.raises(DataError, match=r"frame 2: \(3, 64, 190\) uint8, but vo\.\w+ takes \(3, 64, 192\)"):
            run_exported(path, [np.zeros((3, H, W), np.uint8)] * 2 + [np.zeros((3, H, 190), np.uint8)])
        with pytest.raises(DataError, match=r"frame 0: .* float32"):
            run_exported(path, np.zeros((6, 3, H, W), np.float32))


def test_streams_shorter_than_a_window(exported: dict[str, Path]) -> None:
    np.testing.assert_array_equal(run_exported(exported["onnx"], np.zeros((1, 3, H, W), np.uint8)), np.eye(4)[None])
    with pytest.raises(DataError, match="3 frames are fewer than the window of 5 frames"):
        run_exported(exported["onnx"], np.zeros((3, 3, H, W), np.uint8))


def test_unknown_versions_and_foreign_files_are_refused(exported: dict[str, Path], tmp_path: Path) -> None:
    import onnx

    model = onnx.load(exported["onnx"])
    record = next(p for p in model.metadata_props if p.key == METADATA_KEY)
    record.value = json.dumps({**json.loads(record.value), "format_version": 99})
    onnx.save(model, tmp_path / "future.onnx")
    with pytest.raises(DataError, match="export format version 99 is unknown to this dvo"):
        load_exported(tmp_path / "future.onnx")
    del model.metadata_props[:]
    onnx.save(model, tmp_path / "plain.onnx")
    with pytest.raises(DataError, match="not a dvo export"):
        load_exported(tmp_path / "plain.onnx")
    (tmp_path / "junk.onnx").write_bytes(b"not a model")
    with pytest.raises(DataError, match="not a readable ONNX model"):
        load_exported(tmp_path / "junk.onnx")
    with pytest.raises(DataError, match="exported program not found"):
        load_exported(tmp_path / "missing.pt2")


def test_dvo_export_errors_are_one_line(run: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    cases = [
        (["--ckpt", str(tmp_path / "none.ckpt"), "--format", "onnx", "--out", str(tmp_path / "x.onnx")],
         "checkpoint not found"),
        (["--ckpt", str(run), "--format", "onnx", "--out", str(tmp_path / "x.pt2")], "written to a .onnx file"),
        (["--ckpt", str(run), "--format", "onnx", "--out", str(tmp_path / "x.onnx"), "--seq-len", "1"],
         "--seq-len must be at least 2"),
    ]
    for argv, message in cases:
        assert dvo(["export", *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("dvo export: error: ") and message in err and err.count("\n") == 1
    assert not list(tmp_path.glob("*.onnx"))
