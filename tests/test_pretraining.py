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


STAGES = Path(__file__).parents[1] / "conf" / "stages"
TINY = ["--trainer.max_steps", "2", "--trainer.val_check_interval", "2", "--trainer.log_every_n_steps", "1",
        "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false", "--wandb", "false"]


def test_the_demo_stages_chain_flow_pretraining_pairs_and_the_full_network(tiny_synthetic, tmp_path):
    """Stage 0 renders its flow pairs and trains FlowNetS; stage 1 starts from its encoder; stage 2 from stage 1."""
    runs = ["--runs_dir", str(tmp_path / "runs")]
    width = ["--model.init_args.network.init_args.width", "0.0625"]
    flow = ["fit", "--config", str(STAGES / "demo_flow.yaml"), "--name", "flow", *runs, *TINY, *width,
            "--data.init_args.root", str(tmp_path / "flowdata"), "--data.init_args.pairs", "6",
            "--data.init_args.image_size", "[64, 128]", "--data.init_args.batch_size", "2"]
    assert main(flow) == 0
    (folder,) = (p for p in (tmp_path / "flowdata").iterdir() if not p.name.startswith("."))  # not the lock file
    assert folder.name == "flow-car-6-64x128-seed100-gap1" and (folder / ".complete").is_file()
    flow_ckpt = tmp_path / "runs" / "flow" / "checkpoints" / "last.ckpt"
    data = [arg for key, value in tiny_synthetic.items() for arg in (f"--data.init_args.{key}", value)]
    pairs = ["fit", "--config", str(STAGES / "demo_pairs.yaml"), "--name", "pairs", *runs, *TINY, *width, *data,
             "--data.init_args.batch_size", "4", "--model.init_args.network.init_args.encoder_weights", str(flow_ckpt)]
    assert main(pairs) == 0
    full = ["fit", "--config", str(Path(__file__).parents[1] / "conf" / "demo.yaml"), "--name", "full", *runs, *TINY,
            *width, *data, "--data.init_args.seq_len", "5", "--data.init_args.batch_size", "2",
            "--model.init_args.init_from", str(tmp_path / "runs" / "pairs")]
    assert main(full) == 0
    pairs_config = (tmp_path / "runs" / "pairs" / "config.yaml").read_text()
    assert f"encoder_weights: {flow_ckpt}" in pairs_config
    results = json.loads((tmp_path / "runs" / "full" / "results.json").read_text())
    assert results["fit"]["status"] == "finished" and "val/speed_corr" in results["fit"]["val"]
