"""Errors over the stretches where a method lost track (the paper's robustness claim: the learned network
holds where feature-based VO fails).

A stretch is a run of consecutive frames whose motion a method did not measure (`dvo baseline`'s lost or
rotation-only-while-moving frames). Over stretch [a, b] every method is scored on the motion it gives from
frame a - 1 (the last measured frame) to frame b, against the ground truth's: the translation error as a
percentage of the ground-truth path over the stretch, and the rotation error in degrees. No alignment:
both trajectories start at the same pose and the error is of the relative motion.
"""

from __future__ import annotations

import numpy as np

from dvo.core.poses import inverse, rotation_angle


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True in a (N,) bool array, in order."""
    padded = np.concatenate([[0], np.asarray(mask, np.int8), [0]])
    edges = np.flatnonzero(np.diff(padded))  # starts and ends (exclusive) of the runs, alternating
    return [(int(a), int(b) - 1) for a, b in zip(edges[0::2], edges[1::2], strict=True)]


def stretches(mask: np.ndarray, min_frames: int) -> list[tuple[int, int]]:
    """The runs of `mask` (N,) of at least `min_frames` frames that start after frame 0."""
    return [(a, b) for a, b in runs(mask) if b - a + 1 >= min_frames and a > 0]


def stretch_error(est: np.ndarray, gt: np.ndarray, first: int, last: int) -> dict[str, float]:
    """Error of the motion from frame first - 1 to frame last of (N, 4, 4) estimated against true poses.

    Returns:
        `trans_pct` (translation error / ground-truth path length over the stretch, %), `rot_deg`, `path_m`.
    """
    a = first - 1
    E = inverse(inverse(est[a]) @ est[last]) @ (inverse(gt[a]) @ gt[last])
    path = float(np.linalg.norm(np.diff(gt[a:last + 1, :3, 3], axis=0), axis=1).sum())
    return {"trans_pct": 100.0 * float(np.linalg.norm(E[:3, 3])) / max(path, 1e-9),
            "rot_deg": float(np.degrees(rotation_angle(E[:3, :3]))), "path_m": path}
