"""Test-only references of the official tools' algorithms, shared by the test modules."""

from __future__ import annotations


def take_greedily(candidates: list[tuple[float, float, float]], a: list[float], b: list[float]) -> list[tuple]:
    """`associate.py`'s matching: candidate pairs (|dt|, a, b) sorted, each stamp used once, sorted result."""
    free_a, free_b, matches = set(a), set(b), []
    for _, x, y in sorted(candidates):
        if x in free_a and y in free_b:
            free_a.remove(x)
            free_b.remove(y)
            matches.append((x, y))
    return sorted(matches)
