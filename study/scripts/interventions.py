"""What a trained network's memory and Refining change at test time: its run's test set scored as it is and
with each intervention of `dvo.model.interventions` that applies (alpha uniform, the memory zeroed, Refining's
correction removed where its output is residual), the weights fixed (study/notebook.md, "What the memory
changes at test time").

    .venv/bin/python study/scripts/interventions.py --ckpt runs/evidence_similarity-seed0/checkpoints/last.ckpt \
        [--ckpt ...] [--split train] [--out interventions.json]

Each line gives the run's test metrics (t_rel, r_rel, RPE, speed and yaw-rate correlation; those its
dataset has) and each intervention's change of them. `--split train` scores the training sequences instead
(whole sequences, no augmentation): whether a part that changes nothing on the test set learned anything at
all. `dvo test` cannot do this: it refuses options that differ from the checkpoint's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import lightning as L

from dvo.data.datamodules import sequence_loader
from dvo.inference import instantiate, load_run, without_initial_weights
from dvo.model.interventions import applicable, intervene

METRICS = ("test/t_rel", "test/r_rel", "test/rpe_trans", "test/rpe_rot", "test/speed_corr", "test/yaw_corr")


def score(ckpt: Path, split: str = "test") -> dict[str, dict[str, float]]:
    """{"none" | intervention: {metric: value}} on the run's sequences of `split` ("test", "val" or "train")."""
    module, config = load_run(ckpt)
    data = instantiate(without_initial_weights(config), "data", L.LightningDataModule)
    data.prepare_data()
    loader = sequence_loader(data.sequences(split), num_workers=0)
    trainer = L.Trainer(logger=False, enable_progress_bar=False, enable_checkpointing=False, enable_model_summary=False)

    def test() -> dict[str, float]:
        results = trainer.test(module, dataloaders=loader, verbose=False)[0]
        return {key: float(results[key]) for key in METRICS if key in results}

    scores = {"none": test()}
    for intervention in applicable(module.network):
        with intervene(module.network, intervention):
            scores[intervention.value] = test()
    return scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ckpt", type=Path, action="append", required=True, help="checkpoint of `dvo fit`")
    parser.add_argument("--split", choices=("test", "val", "train"), default="test",
                        help="the run's sequences to score (default: test)")
    parser.add_argument("--out", type=Path, help="write every score here as JSON")
    args = parser.parse_args()
    everything = {}
    for ckpt in args.ckpt:
        scores = everything[str(ckpt)] = score(ckpt, args.split)
        base = scores["none"]
        changes = "; ".join(
            f"{name}: " + ", ".join(f"{key[5:]} {values[key] - base[key]:+.4f}" for key in base)
            for name, values in scores.items() if name != "none"
        )
        print(f"{ckpt}: " + ", ".join(f"{key[5:]} {value:.3f}" for key, value in base.items()) + f" | {changes}")
    if args.out:
        args.out.write_text(json.dumps(everything, indent=1) + "\n")


if __name__ == "__main__":
    main()
