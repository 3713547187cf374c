"""The probes' table: each `runs/probe-*/demo/demo.json` (a `dvo demo --runs-dir runs/probe-<name>`), one row.

    .venv/bin/python study/real-footage/summary.py runs/demo runs/probe-local/demo ...

Columns: the synthetic test (Avg t_rel %, speed and yaw-rate correlation) and the real KITTI 06 sample with
the trained network (speed x truth, speed spread, total yaw; the truth: 1.00, 0.4 %, -1.0 deg).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def row(run: Path) -> str:
    demo = json.loads((run / "demo.json").read_text())
    avg = demo["trained"]["Avg"]
    real = ((demo.get("real") or {}).get("kitti-06") or {}).get("trained") or {}

    def cell(value: float | None, fmt: str) -> str:
        return "-" if value is None else fmt.format(value)

    cells = [cell(avg.get("t_rel"), "{:.2f}"), cell(avg.get("speed_corr"), "{:.2f}"),
             cell(avg.get("yaw_corr"), "{:.2f}"), cell(real.get("speed_ratio"), "{:.2f}"),
             cell(real.get("speed_spread"), "{:.0%}"), cell(real.get("turn_deg"), "{:+.1f}"),
             cell(real.get("rpe_trans"), "{:.3f}"), cell(demo.get("wall_s"), "{:.0f}")]
    return f"| {run} | " + " | ".join(cells) + " |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders holding demo.json")
    args = parser.parse_args()
    print("| run | t_rel % | speed corr | yaw corr | KITTI 06 speed x truth | spread | yaw deg | RPE m/s | wall s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for run in args.runs:
        print(row(run))


if __name__ == "__main__":
    main()
