"""TUM timestamp association, equal to the TUM tool `associate.py`."""

from __future__ import annotations

import numpy as np

MAX_DT = 0.02  # s, the TUM tools' default association tolerance


def associate(
    stamps_a: np.ndarray, stamps_b: np.ndarray, max_dt: float = MAX_DT, offset: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Match two lists of timestamps as the TUM tool `associate.py` does.

    The official tool sorts every pair `(|a - (b + offset)|, a, b)` with `|a - (b + offset)| < max_dt`
    and accepts pairs greedily, each stamp at most once. Here the candidate pairs come from a
    sorted merge (`searchsorted` windows), and the greedy pass runs in rounds: every pair that
    precedes, in that order, all other open pairs sharing one of its stamps (a locally dominant
    edge) belongs to the greedy matching (Preis 1999); those are accepted together, their stamps
    closed, and the rounds repeat. The result equals the official one, ties included.

    Args:
        stamps_a: (Na,) strictly increasing seconds (the TUM tool's first list, ground truth).
        stamps_b: (Nb,) strictly increasing seconds.
        max_dt: largest accepted |dt|, exclusive.
        offset: added to `stamps_b` before matching.

    Returns:
        Indices `(index_a, index_b)`, each (M,) int64, sorted by `index_a`.
    """
    a, b = np.asarray(stamps_a, np.float64), np.asarray(stamps_b, np.float64) + offset
    # Candidate windows, widened so rounding at the window edges cannot lose a pair; exact test below.
    lo = np.searchsorted(b, a - 2 * max_dt)
    counts = np.searchsorted(b, a + 2 * max_dt, side="right") - lo
    index_a = np.repeat(np.arange(len(a)), counts)
    index_b = lo[index_a] + np.arange(len(index_a)) - (np.cumsum(counts) - counts)[index_a]
    dt = np.abs(a[index_a] - b[index_b])
    keep = dt < max_dt
    index_a, index_b, dt = index_a[keep], index_b[keep], dt[keep]
    # Pairs are generated in (a, b) order, so a stable sort by |dt| gives the tool's (|dt|, a, b) order.
    rank = np.empty(len(dt), dtype=np.int64)
    rank[np.argsort(dt, kind="stable")] = np.arange(len(dt))
    open_a, open_b = np.ones(len(a), dtype=bool), np.ones(len(b), dtype=bool)
    matched, alive = np.zeros(len(dt), dtype=bool), np.ones(len(dt), dtype=bool)
    while alive.any():
        live = np.flatnonzero(alive)
        ia, ib, r = index_a[live], index_b[live], rank[live]
        best_a, best_b = np.full(len(a), len(dt)), np.full(len(b), len(dt))
        np.minimum.at(best_a, ia, r)
        np.minimum.at(best_b, ib, r)
        dominant = (best_a[ia] == r) & (best_b[ib] == r)
        open_a[ia[dominant]] = False
        open_b[ib[dominant]] = False
        matched[live[dominant]] = True
        alive &= open_a[index_a] & open_b[index_b]
    return index_a[matched], index_b[matched]
