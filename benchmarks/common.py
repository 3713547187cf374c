"""Timing helpers shared by the benchmark modules: medians of repeats after a warm-up."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field


@dataclass
class Result:
    """One benchmark figure.

    Args:
        suite: the module's short name (`metrics`, `data`, `model`, `train`).
        name: what was measured.
        value: the figure.
        unit: its unit (`s`, `ms/frame`, `frames/s`, `ratio`, `MiB`, `count`).
        note: how it was measured, or the target it is compared with.
    """

    suite: str
    name: str
    value: float
    unit: str
    note: str = ""
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def median_time(fn: Callable[[], object], repeats: int = 7, warmup: int = 1) -> float:
    """Median wall time of `fn()` in seconds over `repeats` calls after `warmup` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
