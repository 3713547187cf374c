"""Target standardisation: the statistics of the training split's poses, stored with the network.

The SE(3) heads predict standardised pose vectors z; the network turns them into metres and radians,

    P_{t-1,t} = z_rel * rel_std + rel_mean                (relative poses, Tracking)
    P_{0,t}   = z_abs * abs_std[t-1] + abs_mean[t-1]      (absolute poses of step t, Refining)

so its outputs are always physical, and the standardised loss (`dvo.model.losses`) weighs every
component by how much it varies in the data. The absolute statistics are per step t: the spread of
P_{0,t} grows with t (on the synthetic car data 0.55 m at t = 1 to 5.5 m at t = 10). They are computed
for `ABS_STEPS` steps, more than any window of the presets; a longer window reuses the last step's.

The statistics are buffers (saved in every checkpoint, loaded with it) and are computed once, when a
run starts training from scratch (`VOModule.setup`); a run initialised from another (`init_from`)
keeps the other's, so its heads keep their meaning. Untouched, they are the identity (mean 0, std 1).
"""

from __future__ import annotations

from collections.abc import Iterable

import torch
from torch import nn

from dvo.geometry import inverse, vec_from_pose
from dvo.model.tracking import POSE_DIM

ABS_STEPS = 16  # steps t of P_{0,t} with their own statistics
STD_FLOOR = 1e-6  # a component that never varies (a planar synthetic motion) keeps a finite scale


def pose_vectors(T_w_c: torch.Tensor, step: int) -> torch.Tensor:
    """Vectors of `inv(T_w_c[i]) @ T_w_c[i + step]` for every i.

    Args:
        T_w_c: (N, 4, 4) poses of one sequence.
        step: frames between the two poses (>= 1).

    Returns:
        (max(N - step, 0), 6) translation and axis-angle vectors.
    """
    if len(T_w_c) <= step:
        return T_w_c.new_zeros(0, POSE_DIM)
    return vec_from_pose(inverse(T_w_c[:-step]) @ T_w_c[step:])


class PoseStats(nn.Module):
    """Per-component mean and std of relative poses and of absolute poses per step.

    Buffers: `rel_mean`, `rel_std` (6,); `abs_mean`, `abs_std` (ABS_STEPS, 6); `fitted` (bool scalar).
    """

    rel_mean: torch.Tensor
    rel_std: torch.Tensor
    abs_mean: torch.Tensor
    abs_std: torch.Tensor
    fitted: torch.Tensor

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("rel_mean", torch.zeros(POSE_DIM))
        self.register_buffer("rel_std", torch.ones(POSE_DIM))
        self.register_buffer("abs_mean", torch.zeros(ABS_STEPS, POSE_DIM))
        self.register_buffer("abs_std", torch.ones(ABS_STEPS, POSE_DIM))
        self.register_buffer("fitted", torch.tensor(False))

    @torch.no_grad()
    def fit(self, trajectories: Iterable[torch.Tensor], skips: Iterable[int] = (1,)) -> PoseStats:
        """Statistics of the training split, in place.

        Args:
            trajectories: (N_k, 4, 4) camera-to-world poses of each training sequence.
            skips: the frame steps training windows use (each one's motion counts).

        Raises:
            ValueError: the sequences are too short for a single relative pose.
        """
        trajectories, skips = [t.double() for t in trajectories], list(skips)
        rel = torch.cat([pose_vectors(T, s) for T in trajectories for s in skips])
        if len(rel) < 2:
            raise ValueError("target statistics need at least two relative poses in the training split")
        self.rel_mean.copy_(rel.mean(0))
        self.rel_std.copy_(rel.std(0).clamp(min=STD_FLOOR))
        for t in range(1, ABS_STEPS + 1):
            v = torch.cat([pose_vectors(T, s * t) for T in trajectories for s in skips])
            if len(v) < 2:  # sequences shorter than this step: keep the previous step's statistics
                self.abs_mean[t - 1], self.abs_std[t - 1] = self.abs_mean[t - 2], self.abs_std[t - 2]
                continue
            self.abs_mean[t - 1] = v.mean(0)
            self.abs_std[t - 1] = v.std(0).clamp(min=STD_FLOOR)
        self.fitted.fill_(True)
        return self

    def _abs(self, steps: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(steps, 6) mean and std of P_{0,t}, t = 1..steps (beyond ABS_STEPS: the last step's)."""
        index = torch.arange(steps, device=self.abs_mean.device).clamp(max=ABS_STEPS - 1)
        return self.abs_mean[index], self.abs_std[index]

    def rel_from_z(self, z: torch.Tensor) -> torch.Tensor:
        """Relative pose vectors from standardised ones: (..., 6) -> (..., 6)."""
        return z * self.rel_std + self.rel_mean

    def rel_z(self, v: torch.Tensor) -> torch.Tensor:
        """Standardised relative pose vectors: (..., 6) -> (..., 6)."""
        return (v - self.rel_mean) / self.rel_std

    def abs_from_z(self, z: torch.Tensor) -> torch.Tensor:
        """Absolute pose vectors of steps 1..L from standardised ones: (B, L, 6) -> (B, L, 6)."""
        mean, std = self._abs(z.shape[1])
        return z * std + mean

    def abs_z(self, v: torch.Tensor) -> torch.Tensor:
        """Standardised absolute pose vectors of steps 1..L: (B, L, 6) -> (B, L, 6)."""
        mean, std = self._abs(v.shape[1])
        return (v - mean) / std

    def as_dict(self) -> dict[str, list]:
        """The statistics as plain lists (for `runs/<name>/target_stats.json`)."""
        return {name: buffer.tolist() for name, buffer in self.named_buffers()}
