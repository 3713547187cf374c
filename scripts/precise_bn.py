"""A trained run's test set scored with its checkpoint's BatchNorm statistics and with them recomputed over many
training batches (`dvo.model.batchnorm`), the weights fixed (docs/results.md, "BatchNorm statistics: where the
checkpoint noise comes from").

    .venv/bin/python scripts/precise_bn.py --ckpt runs/evidence_ablation-full-seed0/checkpoints/last.ckpt \
        [--ckpt ...] [--batches 100] [--save] [--out precise_bn.json]

The batches are the run's own training windows, augmented as in training (seeded: the same batches every
time). `--save` writes the recomputed checkpoint beside the original as `precise_bn.ckpt` (atomically), which
`dvo test --ckpt_path` reads like any other.
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path
from typing import Any

import lightning as L
import torch

from dvo.checkpoint import atomic_torch_save
from dvo.inference import instantiate, load_module, run_config, without_initial_weights
from dvo.model.batchnorm import recalibrate_batchnorm

METRICS = ("test/t_rel", "test/r_rel", "test/rpe_trans", "test/rpe_rot", "test/speed_corr", "test/yaw_corr")


def score(ckpt: Path, batches: int, save: bool, seed: int = 0) -> dict[str, dict[str, float]]:
    """{"saved" | "precise": {metric: value}} on the run's test set; with `save`, also write the checkpoint."""
    module = load_module(ckpt)
    data = instantiate(without_initial_weights(run_config(ckpt)), "data", L.LightningDataModule)
    data.prepare_data()
    trainer = L.Trainer(logger=False, enable_progress_bar=False, enable_checkpointing=False, enable_model_summary=False)

    def test() -> dict[str, float]:
        results = trainer.test(module, datamodule=data, verbose=False)[0]
        return {key: float(results[key]) for key in METRICS if key in results}

    scores = {"saved": test()}

    def step(batch: dict[str, Any]) -> None:
        module.model_step(module.augmentation(batch, train=True))

    with torch.random.fork_rng():
        torch.manual_seed(seed)
        recalibrate_batchnorm(module.network, step, itertools.islice(data.train_dataloader(), batches))
    scores["precise"] = test()
    if save:
        checkpoint = torch.load(ckpt, map_location="cpu", weights_only=False)
        checkpoint["state_dict"] = module.state_dict()
        atomic_torch_save(checkpoint, ckpt.with_name("precise_bn.ckpt"))
    return scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ckpt", type=Path, action="append", required=True, help="checkpoint of `dvo fit`")
    parser.add_argument("--batches", type=int, default=100, help="training batches to average over (default 100)")
    parser.add_argument("--save", action="store_true", help="write <checkpoints>/precise_bn.ckpt")
    parser.add_argument("--out", type=Path, help="write every score here as JSON")
    args = parser.parse_args()
    everything = {}
    for ckpt in args.ckpt:
        scores = everything[str(ckpt)] = score(ckpt, args.batches, args.save)
        print(f"{ckpt}: " + "; ".join(f"{name}: " + ", ".join(f"{key[5:]} {value:.3f}" for key, value in values.items())
                                       for name, values in scores.items()))
    if args.out:
        args.out.write_text(json.dumps(everything, indent=1) + "\n")


if __name__ == "__main__":
    main()
