"""FlowNetS pretraining on the real FlyingChairs pairs, then its encoder loaded into a VO network."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from dvo.cli import main
from dvo.model.network import AdaptiveMemoryVO

CHAIRS_CONFIG = Path(__file__).parents[1] / "conf" / "chairs_pretrain.yaml"


def test_chairs_pretraining_then_vo_network_loads_its_encoder(shared_data, tmp_path):
    root = shared_data / "flyingchairs" / "FlyingChairs_release"
    args = [
        "fit", "--config", str(CHAIRS_CONFIG), "--name", "chairs", "--runs_dir", str(tmp_path), "--wandb", "false",
        "--data.init_args.root", str(root), "--data.init_args.batch_size", "2", "--data.init_args.num_workers", "0",
        "--data.init_args.val_split", "train",  # the 9-pair sample lists no validation pair
        "--model.init_args.network.init_args.width", "0.0625", "--trainer.accelerator", "cpu",
        "--trainer.max_steps", "3", "--trainer.val_check_interval", "3", "--trainer.log_every_n_steps", "1",
        "--trainer.enable_progress_bar", "false",
    ]
    assert main(args) == 0
    run = tmp_path / "chairs"
    results = json.loads((run / "results.json").read_text())
    assert results["fit"]["status"] == "finished"
    assert 0 < results["fit"]["val"]["val/epe"] < 100  # pixels, on the real pairs
    ckpt = run / "checkpoints" / "last.ckpt"
    pretrained = torch.load(ckpt, map_location="cpu", weights_only=True)["state_dict"]
    vo = AdaptiveMemoryVO(width=0.0625, encoder_weights=str(ckpt))
    for key, value in vo.encoder.state_dict().items():
        torch.testing.assert_close(value, pretrained[f"network.encoder.{key}"], rtol=0, atol=0, msg=key)
    fresh = AdaptiveMemoryVO(width=0.0625)
    assert not torch.equal(fresh.encoder.state_dict()["conv1.0.weight"], vo.encoder.state_dict()["conv1.0.weight"])
