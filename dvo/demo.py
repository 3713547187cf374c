"""`dvo demo` (`make demo`): the main job on the embedded default, end to end on a CPU.

1. Evaluates the untrained network (same seed, same architecture) on the test sequences; the preset's
   `SyntheticDataModule` renders its KITTI-layout dataset into `data/synthetic/` on first use.
2. Trains `conf/demo.yaml` (resuming `runs/demo` if it was interrupted).
3. Evaluates the trained network and prints both drift tables side by side, with the paths of the
   checkpoint and the trajectory plots.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from dvo.lit.cli import lightning_main
from dvo.lit.run import RunDir

CONF = Path(__file__).resolve().parents[1] / "conf" / "demo.yaml"


def _test_metrics(run: RunDir) -> dict[str, float]:
    return json.loads(run.results.read_text()).get("test", {}) if run.results.is_file() else {}


def _table(untrained: dict[str, float], trained: dict[str, float]) -> Table:
    sequences = sorted({k.split("/")[-1] for k in trained if k.startswith("test/t_rel/")})
    table = Table(title="KITTI drift on the synthetic test sequences (untrained vs trained)")
    table.add_column("sequence")
    for column in ("t_rel % untrained", "t_rel % trained", "r_rel deg/100m untrained", "r_rel deg/100m trained"):
        table.add_column(column, justify="right")

    def cell(metrics: dict[str, float], key: str) -> str:
        return f"{metrics.get(key, math.nan):.2f}"

    for seq in sequences:
        table.add_row(seq, *(cell(m, f"test/{q}/{seq}") for q in ("t_rel", "r_rel") for m in (untrained, trained)))
    for label, suffix in (("Avg (mean of sequences)", "_avg"), ("Pooled (all segments)", "")):
        table.add_row(label, *(cell(m, f"test/{q}{suffix}") for q in ("t_rel", "r_rel") for m in (untrained, trained)))
    return table


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="dvo demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(CONF), help="the preset to train")
    parser.add_argument("--runs-dir", default="runs")
    args, extra = parser.parse_known_args(argv)
    console = Console()
    start = time.perf_counter()
    common = ["--config", args.config, "--runs_dir", args.runs_dir, *extra]
    untrained, trained = RunDir(Path(args.runs_dir) / "demo-untrained"), RunDir(Path(args.runs_dir) / "demo")
    console.print("[bold]1/3[/] evaluating the untrained network (renders the synthetic data on first use)")
    lightning_main(["test", *common, "--name", untrained.name, "--wandb", "false"])
    console.print("[bold]2/3[/] training (interrupted? the same command resumes)")
    lightning_main(["fit", *common, "--name", trained.name])
    console.print("[bold]3/3[/] evaluating the trained network")
    lightning_main(["test", *common, "--name", trained.name, "--ckpt_path", str(trained.last_checkpoint)])
    console.print(_table(_test_metrics(untrained), _test_metrics(trained)))
    console.print(f"checkpoint: {trained.last_checkpoint}")
    console.print(f"trajectory plots: {trained.root / 'plots'}")
    console.print(f"logs: {trained.root / 'csv'} (CSV), {trained.root / 'wandb'} (wandb offline; `wandb sync` later)")
    console.print(f"wall time: {time.perf_counter() - start:.0f} s")
    return 0
