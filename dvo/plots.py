"""Trajectory plots as the KITTI devkit draws them: top view, drift vs path length, drift vs speed.

Each function returns a matplotlib `Figure` (Agg backend, no display needed); `save` writes it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    import torch

_AXES = {"x": 0, "y": 1, "z": 2}


def top_view(gt_positions: np.ndarray | torch.Tensor, est_positions: np.ndarray | torch.Tensor, plane: str = "xz",
             title: str = "") -> Figure:
    """Both trajectories projected on a plane (`xz` for KITTI's camera frame, `xy` for TUM).

    Args:
        gt_positions: (N, 3) ground truth (numpy, or a CPU tensor).
        est_positions: (M, 3) estimate.
        plane: two of "xyz", horizontal axis first.
        title: figure title.
    """
    h, v = (_AXES[c] for c in plane)
    fig, ax = plt.subplots(figsize=(6, 6))
    for positions, label, style in ((gt_positions, "Ground Truth", "k-"), (est_positions, "Estimate", "b-")):
        p = np.asarray(positions, dtype=np.float64)
        ax.plot(p[:, h], p[:, v], style, label=label, linewidth=1)
    start = np.asarray(gt_positions[0], dtype=np.float64)
    ax.plot([start[h]], [start[v]], "ks", label="Sequence Start")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def _drift_vs(table: list[dict], key: str, xlabel: str, title: str) -> Figure:
    """Translation (%) and rotation (deg/100 m) error against `key` of a per-length or per-speed table."""
    fig, (ax_t, ax_r) = plt.subplots(1, 2, figsize=(10, 4))
    x = [row[key] for row in table]
    ax_t.plot(x, [row["t_rel"] for row in table], "bs-")
    ax_r.plot(x, [row["r_rel"] for row in table], "bs-")
    ax_t.set_ylabel("Translation Error [%]")
    ax_r.set_ylabel("Rotation Error [deg/100 m]")
    for ax in (ax_t, ax_r):
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def drift_vs_length(per_length: list[dict], title: str = "") -> Figure:
    """The devkit's `tl` / `rl` plots from a `per_length` table (`dvo.core.kitti.drift_tables`)."""
    return _drift_vs(per_length, "length", "Path Length [m]", title)


def drift_vs_speed(per_speed: list[dict], title: str = "") -> Figure:
    """The devkit's `ts` / `rs` plots from a `per_speed` table, speed in km/h as the devkit shows it."""
    rows = [{**row, "speed_kmh": row["speed"] * 3.6} for row in per_speed]
    return _drift_vs(rows, "speed_kmh", "Speed [km/h]", title)


def save(fig: Figure, path: str | Path) -> Path:
    """Write `fig` as PNG to `path` (parents created) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
