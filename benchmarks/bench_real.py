"""The real-footage check of the shipped networks (weights/), as `dvo demo` ends with it (`dvo.real_footage`).

Each shipped network reads the real sample of its layout in ../shared/data (KITTI 06 with
weights/kitti-synthetic.ckpt, TUM fr1/rpy's 60 frames with weights/tum-synthetic.ckpt); its untrained twin and
the classic baseline (`dvo baseline`, the truth's step lengths) read it too. One figure per sample, estimator and
quantity: speed x truth, speed spread, total turn (deg, beside the truth's), rotation x truth, rotation and
yaw-rate correlation, RPE over 1 s (m/s, deg/s). No figure without the real data folder or the weights.
"""

from __future__ import annotations

import math
from pathlib import Path

from benchmarks.common import Result
from dvo.inference import load_network
from dvo.real_footage import COLUMNS, REAL_DATA, WEIGHTS, check

SUITE = "real"
ROOT = Path(__file__).resolve().parents[1]
UNITS = {"speed_ratio": "ratio", "speed_spread": "ratio", "turn_deg": "deg", "rotation_ratio": "ratio",
         "rot_corr": "corr", "yaw_corr": "corr", "rpe_trans": "m/s", "rpe_rot": "deg/s"}


def run() -> list[Result]:
    data = (ROOT / REAL_DATA).resolve()
    weights = {layout: ROOT / path for layout, path in WEIGHTS.items()}
    if not data.is_dir() or not any(path.is_file() for path in weights.values()):
        print(f"real: skipped (real data {data} or the weights {', '.join(map(str, weights.values()))} missing)")
        return []
    networks = {layout: load_network(path) if path.is_file() else None for layout, path in weights.items()}
    results = []
    for sample, rows in check(data, networks).items():
        for estimator, figures in rows.items():
            if figures is None:
                continue
            note = f"{sample}, {estimator}; the truth: speed spread {figures.get('gt_speed_spread', math.nan):.3f}, " \
                   f"turn {figures.get('gt_turn_deg', math.nan):+.1f} deg"
            for label, key, _ in COLUMNS:
                value = figures.get(key)
                results.append(Result(SUITE, f"{sample} {estimator}: {label}",
                                      math.nan if value is None else float(value), UNITS[key], note))
    return results
