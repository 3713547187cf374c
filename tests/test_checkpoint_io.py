"""Atomic checkpoint saves and safe loading of foreign checkpoints."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import pytest
import torch

from dvo import checkpoint
from dvo.checkpoint import CheckpointError, atomic_torch_save, load_foreign_checkpoint, load_run_checkpoint
from dvo.cli import main
from dvo.lit.checkpoint_io import AtomicCheckpointIO
from tests.data.kitti.data import write_kitti


def test_a_save_killed_halfway_leaves_the_previous_checkpoint_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.ckpt"
    AtomicCheckpointIO().save_checkpoint({"step": 1, "w": torch.ones(3)}, path)
    real_save = torch.save

    def dying_save(obj, f, *args, **kwargs):
        f.write(b"PK\x03\x04 half a checkpoint")
        raise KeyboardInterrupt  # the process is stopped in the middle of writing

    monkeypatch.setattr(checkpoint.torch, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        atomic_torch_save({"step": 2, "w": torch.zeros(3)}, path)
    monkeypatch.setattr(checkpoint.torch, "save", real_save)
    back = torch.load(path, weights_only=True)
    assert back["step"] == 1 and torch.equal(back["w"], torch.ones(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last.ckpt"]  # no temporary file left


class _Payload:
    def __reduce__(self):
        return (print, ("code ran while loading",))


def test_foreign_checkpoints_load_weights_only(tmp_path):
    good = tmp_path / "good.pth.tar"
    torch.save({"state_dict": {"conv1.0.weight": torch.zeros(2)}}, good)
    assert torch.equal(load_foreign_checkpoint(good)["state_dict"]["conv1.0.weight"], torch.zeros(2))
    evil = tmp_path / "evil.pth.tar"
    with evil.open("wb") as f:
        pickle.dump({"state_dict": _Payload()}, f)
    with pytest.raises(CheckpointError, match=r"evil\.pth\.tar: not a readable weights-only checkpoint"):
        load_foreign_checkpoint(evil)
    with pytest.raises(CheckpointError, match="not found"):
        load_foreign_checkpoint(tmp_path / "missing.ckpt")


def test_unreadable_checkpoints_are_named_with_what_is_wrong_on_one_line(tmp_path):
    good = tmp_path / "good.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(4096)}, "global_step": 1, "pytorch-lightning_version": "2"}, good)
    data = good.read_bytes()
    cases = {
        "scrambled": (data[:200] + bytes(len(data) - 400) + data[-200:], "not a dvo checkpoint: damaged ("),
        "truncated": (data[: len(data) // 2], f"not a dvo checkpoint: truncated ({len(data) // 2} bytes;"),
    }
    for name, (content, message) in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(CheckpointError) as error:
            load_run_checkpoint(tmp_path / name)
        assert str(error.value).startswith(f"{tmp_path / name}: {message}") and "\n" not in str(error.value)
    assert load_run_checkpoint(good)["global_step"] == 1
    evil = tmp_path / "evil.pth.tar"
    with evil.open("wb") as f:
        pickle.dump({"state_dict": _Payload()}, f)
    with pytest.raises(CheckpointError, match="holds Python objects besides tensors") as error:
        load_foreign_checkpoint(evil)
    assert "\n" not in str(error.value)


class _Touch:
    """Unpickled, it creates the file `marker`: the proof that loading ran code."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


ROUTES = ["predict-seq", "export", "report", "weights pack", "test", "validate", "predict", "fit --ckpt_path",
          "init_from a file", "init_from a run folder", "auto-resume"]


@pytest.mark.parametrize("route", ROUTES)
def test_every_route_that_loads_a_checkpoint_refuses_a_pickle_that_runs_code(route, tiny_run, tiny_fit_args,
                                                                             tmp_path, capsys):
    """A run folder whose last.ckpt is a Lightning checkpoint carrying an object that runs code when unpickled:
    each command that loads it refuses it in one line naming it, and the code never runs."""
    runs = Path(tiny_fit_args[tiny_fit_args.index("--runs_dir") + 1])
    run = runs / "evil"
    shutil.copytree(tiny_run, run)
    ckpt, marker = run / "checkpoints" / "last.ckpt", tmp_path / "code-ran"
    torch.save({"state_dict": {}, "global_step": 1, "pytorch-lightning_version": "2.6.6",
                "hyper_parameters": _Touch(marker)}, ckpt)
    fit = ["fit", *tiny_fit_args]
    argv = {
        "predict-seq": ["predict-seq", "--ckpt", str(ckpt), "--dataset", "kitti", "--root", str(tmp_path / "kitti"),
                        "--sequences", "00", "--out", str(tmp_path / "out")],
        "export": ["export", "--ckpt", str(run), "--format", "torch-export", "--out", str(tmp_path / "vo.pt2")],
        "report": ["report", str(run), "--out", str(tmp_path / "report")],
        "weights pack": ["weights", "pack", "--ckpt", str(run), "--out", str(tmp_path / "w.ckpt")],
        "test": ["test", *tiny_fit_args, "--name", "new", "--ckpt_path", str(ckpt)],
        "validate": ["validate", *tiny_fit_args, "--name", "new", "--ckpt_path", str(ckpt)],
        "predict": ["predict", *tiny_fit_args, "--name", "new", "--ckpt_path", str(ckpt)],
        "fit --ckpt_path": [*fit, "--name", "new", "--ckpt_path", str(ckpt)],
        "init_from a file": [*fit, "--name", "new", "--model.init_args.init_from", str(ckpt)],
        "init_from a run folder": [*fit, "--name", "new", "--model.init_args.init_from", str(run)],
        "auto-resume": [*fit, "--name", "evil"],
    }[route]
    write_kitti(tmp_path / "kitti")
    assert main(argv) == 2
    lines = [line for line in capsys.readouterr().err.strip().splitlines() if "Seed set" not in line]
    assert len(lines) == 1, lines
    assert f"{ckpt}: " in lines[0] and "holds Python objects besides tensors" in lines[0]
    assert not marker.exists()
