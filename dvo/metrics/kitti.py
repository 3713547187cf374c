"""KITTI odometry drift as a DDP-safe torchmetrics `Metric`; the devkit's formulas are `dvo.core.kitti`."""

from __future__ import annotations

import torch

from dvo.core.kitti import Segments, drift_report, segment_errors
from dvo.core.poses import scale_translations
from dvo.metrics.sequences import SequenceMetric, to_numpy


class KittiDrift(SequenceMetric):
    """KITTI drift over whole sequences, pooled and per sequence.

    `update(est, gt, sequence)` takes the complete trajectory of one sequence ((N, 4, 4) each;
    frame i on row i). `compute()` returns the pooled values over all segments of all sequences
    (`t_rel`, `r_rel`, `n_segments`, `per_length`, `per_speed`), `per_sequence` (the same per
    sequence name) and `average` (the plain mean of the per-sequence `t_rel` and `r_rel`), as
    `dvo.core.kitti.drift_report`.
    """

    ROWS = ("t_err", "r_err", "length", "speed")

    def update(self, est: torch.Tensor, gt: torch.Tensor, sequence: str = "", scale: float = 1.0) -> None:
        """Add one sequence; `scale` multiplies the estimated translations first (monocular methods)."""
        s = segment_errors(scale_translations(to_numpy(est), scale), to_numpy(gt))
        self._append(sequence, {"t_err": s.t_err, "r_err": s.r_err, "length": s.length, "speed": s.speed})

    def compute(self) -> dict:
        return drift_report({name: Segments(**rows) for name, (rows, _) in self._by_sequence().items()})
