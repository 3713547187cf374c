"""Small statistics shared by the metrics: RMSE, Pearson correlation, means over sequences."""

from __future__ import annotations

import math

import numpy as np


def rmse(x: np.ndarray) -> float:
    """`sqrt(mean(x^2))` of (N,) values; nan when empty."""
    x = np.asarray(x, dtype=np.float64)
    return float(np.sqrt(np.mean(x * x))) if len(x) else math.nan


def pearson(a: np.ndarray, b: np.ndarray, min_std: float = 0.0) -> float:
    """Pearson correlation of two (n,) series; nan if n < 2, either is constant, or the std of `b` (the truth)
    is below `min_std`."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if len(a) < 2 or float(np.std(b, ddof=1)) < min_std:
        return math.nan
    a, b = a - a.mean(), b - b.mean()
    denominator = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b) / denominator if denominator > 0 else math.nan


def average(per_sequence: dict[str, dict], keys: tuple[str, ...]) -> dict[str, float]:
    """Plain mean over sequences of each key (the papers' "Avg" row); nan without sequences."""
    if not per_sequence:
        return dict.fromkeys(keys, math.nan)
    return {k: sum(v[k] for v in per_sequence.values()) / len(per_sequence) for k in keys}


def mean_measured(values: list[float]) -> float:
    """Mean of the values that are not nan ("not measurable"); nan if none is."""
    measured = [v for v in values if not math.isnan(v)]
    return sum(measured) / len(measured) if measured else math.nan
