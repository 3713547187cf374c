"""Trajectory plots as the KITTI devkit draws them: top view, drift vs path length, drift vs speed.

Each function returns a matplotlib `Figure` (Agg backend, no display needed); `save` writes it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from dvo.atomic import replacing

if TYPE_CHECKING:
    import torch

_AXES = {"x": 0, "y": 1, "z": 2}
# tab10 is a ListedColormap (RGB tuples); matplotlib's stubs type get_cmap as the base Colormap
_COLOURS: tuple[tuple[float, float, float], ...] = plt.get_cmap("tab10").colors  # type: ignore[attr-defined]


def _colour(i: int) -> tuple[float, float, float]:
    """The colour of the `i`-th method on a figure (tab10, cycled)."""
    return _COLOURS[i % len(_COLOURS)]


def top_view(gt_positions: np.ndarray | torch.Tensor | None, estimates: Mapping[str, np.ndarray | torch.Tensor],
             plane: str = "xz", title: str = "") -> Figure:
    """The ground truth and every estimate projected on a plane (`xz` for KITTI's camera frame, `xy` for TUM).

    Args:
        gt_positions: (N, 3) ground truth (numpy, or a CPU tensor); None for footage without one (the start
            marked at the first estimate's start).
        estimates: label -> (M, 3) estimated positions, each in its own colour.
        plane: two of "xyz", horizontal axis first.
        title: figure title.
    """
    h, v = (_AXES[c] for c in plane)
    fig, ax = plt.subplots(figsize=(6, 6))
    if gt_positions is not None:
        ax.plot(*np.asarray(gt_positions, dtype=np.float64)[:, [h, v]].T, "k-", label="Ground Truth", linewidth=1)
    for i, (label, positions) in enumerate(estimates.items()):
        p = np.asarray(positions, dtype=np.float64)
        ax.plot(p[:, h], p[:, v], "-", color=_colour(i), label=label, linewidth=1)
    first = next(iter(estimates.values())) if gt_positions is None else gt_positions
    start = np.asarray(first, dtype=np.float64)[0]
    ax.plot([start[h]], [start[v]], "ks", label="Sequence Start")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def _drift_vs(tables: Mapping[str, list[dict]], key: str, xlabel: str, title: str) -> Figure:
    """Translation (%) and rotation (deg/100 m) error against `key` of per-length or per-speed tables, one line
    per label."""
    fig, (ax_t, ax_r) = plt.subplots(1, 2, figsize=(10, 4))
    for i, (label, table) in enumerate(tables.items()):
        x = [row[key] for row in table]
        ax_t.plot(x, [row["t_rel"] for row in table], "s-", color=_colour(i), label=label)
        ax_r.plot(x, [row["r_rel"] for row in table], "s-", color=_colour(i), label=label)
    ax_t.set_ylabel("Translation Error [%]")
    ax_r.set_ylabel("Rotation Error [deg/100 m]")
    for ax in (ax_t, ax_r):
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def drift_vs_length(per_length: Mapping[str, list[dict]], title: str = "") -> Figure:
    """The devkit's `tl` / `rl` plots from `per_length` tables (`dvo.core.kitti.drift_tables`), label -> table."""
    return _drift_vs(per_length, "length", "Path Length [m]", title)


def drift_vs_speed(per_speed: Mapping[str, list[dict]], title: str = "") -> Figure:
    """The devkit's `ts` / `rs` plots from `per_speed` tables, label -> table; speed in km/h as the devkit shows it."""
    rows = {label: [{**row, "speed_kmh": row["speed"] * 3.6} for row in table] for label, table in per_speed.items()}
    return _drift_vs(rows, "speed_kmh", "Speed [km/h]", title)


def save_drift(results: Mapping[str, dict], title: str, folder: str | Path, prefix: str = "") -> list[Path]:
    """Write `<prefix>drift_vs_length.png` and `<prefix>drift_vs_speed.png` into `folder`, one line per label of
    `results` (label -> a drift result with `per_length` and `per_speed` tables)."""
    return [save(drift_vs_length({label: r["per_length"] for label, r in results.items()}, title),
                 Path(folder) / f"{prefix}drift_vs_length.png"),
            save(drift_vs_speed({label: r["per_speed"] for label, r in results.items()}, title),
                 Path(folder) / f"{prefix}drift_vs_speed.png")]


def save(fig: Figure, path: str | Path) -> Path:
    """Write `fig` as PNG to `path` (parents created, atomically: `dvo.atomic`) and close it."""
    try:
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=100)
    finally:
        plt.close(fig)
    return Path(path)
