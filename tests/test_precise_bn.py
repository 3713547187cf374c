"""`dvo fit --precise_bn_batches N`: the final `last.ckpt` holds BatchNorm statistics recomputed over N training
batches (flip-balanced), the same as recomputing them afterwards; the weights are those of a run without it, and
a relaunch neither redoes nor loses it."""

from __future__ import annotations

import shutil
from pathlib import Path

import lightning as L
import torch

from dvo.cli import main
from dvo.inference import instantiate, load_module, run_config, without_initial_weights
from dvo.lit.precise_bn import recalibrate
from tests.conftest import fit_args

DEMO_SEED = 0  # conf/demo.yaml's seed_everything


def _state(run: Path) -> dict[str, torch.Tensor]:
    return torch.load(run / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)["state_dict"]


def _split(state: dict[str, torch.Tensor]) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """(weights, BatchNorm running statistics) of a module's state dict."""
    running = {k: v for k, v in state.items() if k.endswith(("running_mean", "running_var"))}
    return {k: v for k, v in state.items() if k not in running and "num_batches_tracked" not in k}, running


def test_the_final_checkpoint_holds_recomputed_statistics_and_a_relaunch_keeps_them(tiny_synthetic, tmp_path):
    args = fit_args(tiny_synthetic, tmp_path)
    precise = [*args, "--precise_bn_batches", "3", "--model.init_args.network.init_args.batch_norm", "true"]
    assert main(["fit", *args, "--model.init_args.network.init_args.batch_norm", "true", "--name", "plain"]) == 0
    assert main(["fit", *precise, "--name", "precise"]) == 0
    plain_weights, plain_stats = _split(_state(tmp_path / "plain"))
    weights, stats = _split(_state(tmp_path / "precise"))
    assert plain_stats and plain_weights.keys() == weights.keys()
    for key, value in plain_weights.items():  # the recalibration leaves training as it was
        torch.testing.assert_close(weights[key], value, msg=key)
    assert any(not torch.allclose(stats[k], plain_stats[k]) for k in stats)
    kept = torch.load(tmp_path / "precise" / "checkpoints" / "running_bn.ckpt", weights_only=True)["state_dict"]
    for key, value in _state(tmp_path / "plain").items():  # the checkpoint as trained is kept
        torch.testing.assert_close(kept[key], value, msg=key)

    # The same as recomputing them afterwards from the plain run's checkpoint.
    ckpt = tmp_path / "plain" / "checkpoints" / "last.ckpt"
    module = load_module(ckpt)
    data = instantiate(without_initial_weights(run_config(ckpt)), "data", L.LightningDataModule)
    torch.manual_seed(DEMO_SEED)  # the run's seed orders its training windows
    assert recalibrate(module, data.train_dataloader(), 3, seed=DEMO_SEED) == 6  # each batch as is and mirrored
    for key, value in _split(module.state_dict())[1].items():
        torch.testing.assert_close(stats[key], value, msg=key)

    # A relaunch of the finished run does not recompute them again.
    last = tmp_path / "precise" / "checkpoints" / "last.ckpt"
    before = last.read_bytes()
    assert main(["fit", *precise, "--name", "precise"]) == 0
    assert last.read_bytes() == before

    # Relaunched with another number of batches: recomputed from the same weights, the checkpoint as trained kept.
    running = tmp_path / "precise" / "checkpoints" / "running_bn.ckpt"
    trained = running.read_bytes()
    precise[precise.index("--precise_bn_batches") + 1] = "2"
    assert main(["fit", *precise, "--name", "precise"]) == 0
    assert running.read_bytes() == trained
    assert any(not torch.allclose(_split(_state(tmp_path / "precise"))[1][k], stats[k]) for k in stats)
    precise[precise.index("--precise_bn_batches") + 1] = "3"

    # A finished run whose recalibration was never saved (stopped during it) gets it on the relaunch.
    shutil.copytree(tmp_path / "plain", tmp_path / "late")
    assert main(["fit", *precise, "--name", "late"]) == 0
    for key, value in _split(_state(tmp_path / "late"))[1].items():
        torch.testing.assert_close(stats[key], value, msg=key)
