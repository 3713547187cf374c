"""Atomic checkpoint saves and safe loading of foreign checkpoints."""

from __future__ import annotations

import pickle

import pytest
import torch

from dvo import checkpoint
from dvo.checkpoint import CheckpointError, atomic_torch_save, load_foreign_checkpoint, load_run_checkpoint
from dvo.lit.checkpoint_io import AtomicCheckpointIO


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
