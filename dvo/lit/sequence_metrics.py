"""Trajectory metrics over whole sequences during validation and test.

`SequenceMetrics` routes each sequence to the metric its dataset is judged by (KITTI drift for
KITTI-like sequences, TUM RPE for TUM-like ones; ATE for both) and flattens the results into scalars
for the loggers: `t_rel`, `r_rel` (pooled over all segments, as the KITTI server), `t_rel_avg`,
`r_rel_avg` (plain mean of sequences, the paper's Avg row), `t_rel/<seq>`, `r_rel/<seq>`, `rpe_trans`,
`rpe_rot` (and per sequence), `ate` (RMSE over the positions of all sequences: with KITTI- and
TUM-like data mixed, read the per-sequence `ate/<seq>`), and the learning diagnostics of
`dvo.metrics.motion` for every sequence: `speed_corr/<seq>`, `yaw_corr/<seq>` and their means over the
sequences `speed_corr`, `yaw_corr` (a warning names a sequence whose estimate is nearly constant).
Keys of a dataset that saw no sequence are left out.
"""

from __future__ import annotations

import warnings

import torch
from torch import nn

from dvo.datasets import DRIFT, profile
from dvo.geometry import AlignMode
from dvo.metrics.ate import AbsoluteTrajectoryError
from dvo.metrics.kitti import KittiDrift
from dvo.metrics.motion import MotionCorrelation, is_constant, motion_diagnostics
from dvo.metrics.tum import RelativePoseError


class SequenceMetrics(nn.Module):
    """KITTI drift, TUM RPE and ATE over the sequences of one split."""

    def __init__(self) -> None:
        super().__init__()
        self.kitti = KittiDrift()
        self.rpe = RelativePoseError()
        self.ate = AbsoluteTrajectoryError(align=AlignMode.SE3)
        self.motion = MotionCorrelation()
        # sequence -> (est, gt, timestamps, dataset)
        self.trajectories: dict[str, tuple[torch.Tensor, torch.Tensor, torch.Tensor, str]] = {}

    def update(
        self, est: torch.Tensor, gt: torch.Tensor, timestamps: torch.Tensor, sequence: str, dataset: str
    ) -> None:
        """One whole sequence: est, gt (N, 4, 4), timestamps (N,) seconds."""
        est, gt, timestamps = est.double(), gt.double(), timestamps.double()
        if profile(dataset).evaluation is DRIFT:
            self.kitti.update(est, gt, sequence=sequence)
        else:
            self.rpe.update(timestamps, est, timestamps, gt, sequence=sequence)
        self.ate.update(est, gt, sequence=sequence)
        self.trajectories[sequence] = (est.cpu(), gt.cpu(), timestamps.cpu(), dataset)
        self.motion.update(est, gt, sequence=sequence)
        diagnostics = motion_diagnostics(est, gt)
        if is_constant(diagnostics):
            warnings.warn(f"sequence {sequence}: the estimated per-frame speed is nearly constant (its std is "
                          f"{diagnostics['speed_std_ratio']:.3f} of the truth's): the network does not "
                          f"read the motion from the images", stacklevel=2)

    def compute(self) -> dict[str, float]:
        """Every metric is computed on every rank (their DDP sync is collective), also without data."""
        out: dict[str, float] = {}
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*was called before the ``update`` method.*")
            kitti, rpe, ate = self.kitti.compute(), self.rpe.compute(), self.ate.compute()
            motion = self.motion.compute()
        if kitti["per_sequence"]:  # KITTI-like sequences seen (t_rel is nan when none is 100 m long)
            out.update(t_rel=kitti["t_rel"], r_rel=kitti["r_rel"])
            out.update(t_rel_avg=kitti["average"]["t_rel"], r_rel_avg=kitti["average"]["r_rel"])
            for name, values in kitti["per_sequence"].items():
                out[f"t_rel/{name}"], out[f"r_rel/{name}"] = values["t_rel"], values["r_rel"]
        if rpe["per_sequence"]:
            out.update(rpe_trans=rpe["rpe_trans"], rpe_rot=rpe["rpe_rot"])
            for name, values in rpe["per_sequence"].items():
                out[f"rpe_trans/{name}"], out[f"rpe_rot/{name}"] = values["rpe_trans"], values["rpe_rot"]
        if ate["n_positions"] > 0:
            out["ate"] = ate["ate"]
            out.update({f"ate/{name}": values["ate"] for name, values in ate["per_sequence"].items()})
        if motion["per_sequence"]:
            for key in ("speed_corr", "yaw_corr"):
                out[key] = motion[key]
                out.update({f"{key}/{name}": d[key] for name, d in motion["per_sequence"].items()})
        return {k: float(v) for k, v in out.items()}

    def reset(self) -> None:
        for metric in (self.kitti, self.rpe, self.ate, self.motion):
            metric.reset()
        self.trajectories = {}
