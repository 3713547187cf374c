"""The sequence-length and attention-ablation sweep callbacks in a real `dvo fit` (CSV metrics)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from dvo.cli import main

METRICS = ("t_rel", "r_rel", "ate")
CALLBACKS = [
    "--trainer.callbacks+=dvo.lit.callbacks.SeqLenValidation",
    "--trainer.callbacks.lengths=[3, 5]",
    "--trainer.callbacks+=dvo.lit.callbacks.AttentionAblationValidation",
]


def test_extra_validations_log_their_tables_into_the_run_metrics(tiny_fit_args):
    args = [*tiny_fit_args, "--trainer.max_steps", "3", "--name", "sweeps", *CALLBACKS,
            "--model.init_args.network.init_args.theta_trans", "0.6",  # several slots to attend to
            # Refining's own pose, not a correction that starts near 0 and hides the attention after 3 steps
            "--model.init_args.network.init_args.refining_output", "absolute"]
    assert main(["fit", *args]) == 0
    runs = Path(args[args.index("--runs_dir") + 1])
    rows = list(csv.DictReader((runs / "sweeps" / "csv" / "version_0" / "metrics.csv").open()))
    (row,) = [{k: float(v) for k, v in r.items() if v} for r in rows if r.get("val/t_rel")]  # one validation
    for metric in METRICS:
        full = row[f"val_ablation/full/{metric}"]
        for key in (f"val_seq_len/T3/{metric}", f"val_seq_len/T5/{metric}",
                    f"val_ablation/no_temporal/{metric}", f"val_ablation/no_spatial/{metric}"):
            assert math.isfinite(row[key]), key
        # The run validates with its training length (5) and its full network: the same values.
        assert row[f"val_seq_len/T5/{metric}"] == row[f"val/{metric}"] == full
        assert row[f"val_seq_len/T3/{metric}"] != full
    # Switching an attention off changes the trajectory (slightly, after 3 steps). The temporal attention's
    # softmax of cosine similarities is nearly uniform between similar hidden states, so after 3 steps only
    # the channel attention is sure to leave a trace in float32 metrics.
    assert any(row[f"val_ablation/no_spatial/{m}"] != row[f"val_ablation/full/{m}"] for m in METRICS)


def test_progress_bar_title_of_step_and_epoch_limited_fits():
    from types import SimpleNamespace

    from dvo.lit.callbacks import StepProgressBar

    bar = StepProgressBar()
    bar._trainer = SimpleNamespace(max_epochs=-1, max_steps=1500)
    assert bar._get_train_description(1).strip() == "Epoch 1 of max_steps 1500"
    bar._trainer = SimpleNamespace(max_epochs=10, max_steps=-1)
    assert bar._get_train_description(3).strip() == "Epoch 3/9"
