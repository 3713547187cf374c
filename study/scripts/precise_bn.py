"""A trained run's test set scored with its checkpoint's BatchNorm statistics and with them recomputed over many
training batches (`dvo.lit.precise_bn`, what `dvo fit --precise_bn_batches N` does at the end of training), the
weights fixed (study/notebook.md, "BatchNorm statistics: where the checkpoint noise comes from").

    .venv/bin/python study/scripts/precise_bn.py --ckpt runs/evidence_ablation-full-seed0/checkpoints/last.ckpt \
        [--ckpt ...] [--batches 100] [--no-mirror] [--save] [--out precise_bn.json]

The batches are the run's own first training windows, augmented as in training (seeded with the run's seed, or
`--seed`: the same batches every time, those `dvo fit --precise_bn_batches` uses); where the run trained with
flips, each batch is used as is and mirrored (flip-balanced statistics: with plain batches the share of
mirrored windows among them biases the predicted yaw rate, and the same weights gave t_rel 6.3 or 11.5 from two
draws of 100 batches; flip-balanced 6.2-7.2 over three draws). `--save` writes the recomputed checkpoint beside
the original as `precise_bn.ckpt` (atomically), which `dvo test --ckpt_path` reads like any other.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import lightning as L
import torch

from dvo.checkpoint import atomic_torch_save
from dvo.inference import instantiate, load_run, without_initial_weights
from dvo.lit.precise_bn import recalibrate

METRICS = ("test/t_rel", "test/r_rel", "test/rpe_trans", "test/rpe_rot", "test/speed_corr", "test/yaw_corr")


def score(ckpt: Path, batches: int, mirror: bool | None, save: bool, seed: int | None = None
          ) -> dict[str, dict[str, float]]:
    """{"saved" | "precise": {metric: value}} on the run's test set; with `save`, also write the checkpoint.
    `mirror` None: mirror where the run's augmentation flips. `seed` None: the run's `seed_everything`, which
    orders its training windows and draws their augmentation, as `dvo fit --precise_bn_batches` does."""
    module, config = load_run(ckpt)
    data = instantiate(without_initial_weights(config), "data", L.LightningDataModule)
    data.prepare_data()
    trainer = L.Trainer(logger=False, enable_progress_bar=False, enable_checkpointing=False, enable_model_summary=False)

    def test() -> dict[str, float]:
        results = trainer.test(module, datamodule=data, verbose=False)[0]
        return {key: float(results[key]) for key in METRICS if key in results}

    scores = {"saved": test()}

    seed = int(config.get("seed_everything") or 0) if seed is None else seed
    torch.manual_seed(seed)  # the order of the training windows (`EpochSampler` reads torch's initial seed)
    recalibrate(module, data.train_dataloader(), batches, mirror, seed)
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
    parser.add_argument("--no-mirror", dest="mirror", action="store_false", default=None,
                        help="plain batches only (default: each batch also mirrored where the run trained with flips)")
    parser.add_argument("--seed", type=int, help="orders the batches and draws their augmentation (default: the run's)")
    parser.add_argument("--save", action="store_true", help="write <checkpoints>/precise_bn.ckpt")
    parser.add_argument("--out", type=Path, help="write every score here as JSON")
    args = parser.parse_args()
    everything = {}
    for ckpt in args.ckpt:
        scores = everything[str(ckpt)] = score(ckpt, args.batches, args.mirror, args.save, args.seed)
        print(f"{ckpt}: " + "; ".join(f"{name}: " + ", ".join(f"{key[5:]} {value:.3f}" for key, value in values.items())
                                       for name, values in scores.items()))
    if args.out:
        args.out.write_text(json.dumps(everything, indent=1) + "\n")


if __name__ == "__main__":
    main()
