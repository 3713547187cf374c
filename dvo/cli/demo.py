"""`dvo demo` (`make demo`): the main job on the embedded default, end to end on a CPU.

1. Evaluates the untrained network (same seed, same architecture, the target statistics of the training
   split) on the test sequences; the preset's `SyntheticDataModule` renders its KITTI-layout dataset into
   `data/synthetic/` on first use.
2. Trains the staged recipe (docs/training.md, "Staged training"): stage 0 `conf/stages/demo_flow.yaml`
   (FlowNetS on rendered optical flow) into `runs/demo-flow`, stage 1 `conf/stages/demo_pairs.yaml`
   (Tracking on random pairs, from stage 0's encoder) into `runs/demo-pairs`, stage 2 `conf/demo.yaml` (the
   full network on windows, initialised from stage 1) into `runs/demo`. An interrupted stage resumes; a
   finished one is skipped.
3. Evaluates the trained network, prints the drift and the learning diagnostics (per-frame speed and yaw-rate
   correlation) side by side, and writes them to `runs/demo/demo.json`:
   `{"untrained": {"Avg": {...}, "<sequence>": {...}}, "trained": {...}, "wall_s": seconds}`, each entry
   with `t_rel` (%), `r_rel` (deg/100 m), `speed_corr`, `yaw_corr` (null where not measurable); a TUM-layout
   chain (`--config conf/tum_synthetic.yaml ...`) has `rpe_trans` (m/s) and `rpe_rot` (deg/s) in place of the
   drift.
4. Checks the networks on real footage (`dvo.real_footage`): the real KITTI 06 sample of `--real-data` with the
   network of that layout, its untrained twin and the classic baseline, and the same for the real TUM fr1/rpy
   sample: the trained network reads the sample of its own layout, the shipped weights (weights/) the other.
   It prints a second table and writes it under `"real"`: sample -> `trained` | `untrained` | `baseline` ->
   `speed_ratio`, `speed_spread`, `turn_deg`, `rotation_ratio`, `rot_corr`, `yaw_corr`, `rpe_trans`, `rpe_rot`
   and the truth's `gt_speed_spread`, `gt_turn_deg` (`dvo.core.motion.footage_figures`); `"real": null`
   without the folder.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from dvo.console import console as command_console
from dvo.errors import ConfigError
from dvo.inference import load_network
from dvo.jsonfile import without_nan, write_json
from dvo.lit.cli import lightning_main
from dvo.lit.run import RunDir, RunResults
from dvo.real_footage import REAL_DATA, WEIGHTS, check, networks_for, real_table

FIT_ARGUMENTS = True  # `dvo demo -- --trainer.max_steps 20`: to every stage's `dvo fit` and `dvo test`
CONF = Path("conf/demo.yaml")  # the project's presets, relative to its root (where `make demo` runs)
PAIRS_CONF = Path("conf/stages/demo_pairs.yaml")
FLOW_CONF = Path("conf/stages/demo_flow.yaml")
# The columns of the synthetic table and of demo.json's entries, by the test data's layout: quantity ->
# (header, the results.json key of the Avg row). KITTI: the devkit's drift; TUM: RPE over 1 s (rooms are far
# shorter than the devkit's 100 m segments). Both: the learning diagnostics.
DIAGNOSTICS = {"speed_corr": ("speed corr", "test/speed_corr"), "yaw_corr": ("yaw-rate corr", "test/yaw_corr")}
COLUMNS = {"kitti": {"t_rel": ("t_rel %", "test/t_rel_avg"), "r_rel": ("r_rel deg/100m", "test/r_rel_avg"),
                     **DIAGNOSTICS},
           "tum": {"rpe_trans": ("RPE m/s", "test/rpe_trans"), "rpe_rot": ("RPE deg/s", "test/rpe_rot"),
                   **DIAGNOSTICS}}


def _layout(test: dict[str, float]) -> str:
    """The layout of the test values: `tum` where they hold RPE and no drift, else `kitti`."""
    return "tum" if "test/rpe_trans" in test and "test/t_rel_avg" not in test else "kitti"


def summary(test: dict[str, float]) -> dict[str, dict[str, float | None]]:
    """demo.json's entry of one network from its `results.json` test values: `Avg` and each test sequence,
    with the quantities of `COLUMNS` of their layout."""
    columns = COLUMNS[_layout(test)]
    first = next(iter(columns))
    sequences = sorted({k.split("/")[-1] for k in test if k.startswith(f"test/{first}/")})
    out = {"Avg": {q: test.get(key) for q, (_, key) in columns.items()}}
    for seq in sequences:
        out[seq] = {q: test.get(f"test/{q}/{seq}") for q in columns}
    return without_nan(out)


def _table(untrained: dict[str, dict], trained: dict[str, dict]) -> Table:
    """One row per test sequence and the Avg; each cell `untrained -> trained`."""
    table = Table(title="Synthetic test sequences, untrained -> trained")
    table.add_column("sequence")
    layout = "tum" if "rpe_trans" in trained["Avg"] else "kitti"
    for header, _ in COLUMNS[layout].values():
        table.add_column(header, justify="right")

    def cell(name: str, q: str) -> str:
        values = [m.get(name, {}).get(q) for m in (untrained, trained)]
        return " -> ".join("-" if v is None else f"{v:.2f}" for v in values)

    for name in [k for k in trained if k != "Avg"] + ["Avg"]:
        table.add_row(name, *(cell(name, q) for q in COLUMNS[layout]))
    return table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=CONF, help="the preset of the last stage (the full network)")
    parser.add_argument("--pairs-config", type=Path, default=PAIRS_CONF,
                        help="the preset of stage 1 (Tracking on pairs)")
    parser.add_argument("--flow-config", type=Path, default=FLOW_CONF, help="the preset of stage 0 (flow pretraining)")
    parser.add_argument("--runs-dir", default="runs")
    parser.add_argument("--real-data", type=Path, default=REAL_DATA,
                        help="the real samples (KITTI 06, TUM fr1/rpy) of the real-footage check")


def _check_presets(args: argparse.Namespace) -> None:
    """ConfigError naming a preset file that is not there (the defaults are relative to the project's root)."""
    for option, path in (("--config", args.config), ("--pairs-config", args.pairs_config),
                         ("--flow-config", args.flow_config)):
        if not path.is_file():
            raise ConfigError(f"{path}: preset not found ({option}); run `dvo demo` in the project's root, where "
                              f"conf/ is, or pass {option}")


def _real(args: argparse.Namespace, checkpoint: Path, console: Console) -> dict[str, Any] | None:
    """demo.json's `"real"` (`dvo.real_footage.check`), the table printed; None without the real data."""
    if not args.real_data.is_dir():
        console.print(f"real-footage check skipped: no real data at {args.real_data} (--real-data)")
        return None
    networks = networks_for(load_network(checkpoint))
    for layout in (layout for layout, network in networks.items() if network is None):
        console.print(f"no {layout}-layout network ({WEIGHTS[layout]} is not there): its rows stay empty")
    real = check(args.real_data, networks)
    console.print(real_table(real))
    return real


def run(args: argparse.Namespace) -> int:
    _check_presets(args)
    extra = args.fit_args
    console = command_console()
    start = time.perf_counter()
    runs = Path(args.runs_dir)
    untrained, flow, pairs, trained = (RunDir(runs / name) for name in ("demo-untrained", "demo-flow", "demo-pairs",
                                                                         "demo"))
    common = ["--runs_dir", args.runs_dir, *extra]
    final = ["--config", str(args.config), *common]
    console.print("[bold]1/6[/] evaluating the untrained network (renders the synthetic data on first use)")
    lightning_main(["test", *final, "--name", untrained.name, "--wandb", "false"])
    console.print("[bold]2/6[/] stage 0: the encoder learns optical flow on rendered pairs (interrupted? the same "
                  "command resumes)")
    lightning_main(["fit", "--config", str(args.flow_config), *common, "--name", flow.name])
    console.print("[bold]3/6[/] stage 1: Tracking on random pairs, from stage 0's encoder")
    lightning_main(["fit", "--config", str(args.pairs_config), *common, "--name", pairs.name,
                    "--model.init_args.network.init_args.encoder_weights", str(flow.last_checkpoint)])
    console.print("[bold]4/6[/] stage 2: the full network on windows, from stage 1's weights")
    lightning_main(["fit", *final, "--name", trained.name, "--model.init_args.init_from", str(pairs.root)])
    console.print("[bold]5/6[/] evaluating the trained network")
    lightning_main(["test", *final, "--name", trained.name, "--ckpt_path", str(trained.last_checkpoint)])
    result: dict[str, Any] = {"untrained": summary(RunResults.read(untrained).test),
                              "trained": summary(RunResults.read(trained).test)}
    console.print(_table(result["untrained"], result["trained"]))
    console.print("[bold]6/6[/] the real-footage check")
    result["real"] = _real(args, trained.last_checkpoint, console)
    result["wall_s"] = round(time.perf_counter() - start, 1)
    write_json(trained.root / "demo.json", result)
    console.print(f"results: {trained.root / 'demo.json'}")
    console.print(f"checkpoint: {trained.last_checkpoint}")
    console.print(f"trajectory plots: {trained.root / 'plots'}")
    console.print(f"logs: {trained.root / 'csv'} (CSV), {trained.root / 'wandb'} (wandb offline; `wandb sync` later)")
    console.print(f"wall time: {result['wall_s']:.0f} s")
    return 0
