"""Losses: the paper's L_local + L_global (Sec. 3.5, the default), the standardised loss, and FlowNetS's
multi-scale EPE for pretraining.

Why two VO losses (docs/model.md, "Losses"): on raw network outputs the paper's plain error norms with
k = 100 made rotation outweigh translation about 64:1, mostly from sub-pixel pitch and roll wobble, and the
first version learned a constant. The standardised loss divides every component's error by its spread in
the training split (`PoseStats`). Measured once the network's outputs are standardised too (its heads
predict `z`, `PoseStats` maps them to metres and radians) and the rest of the recipe is in place, the
paper's loss learns as fast or faster, so it is the default; the standardised loss generalised better to
unseen sequences in the demo, which uses it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import torch
import torch.nn.functional as F

from dvo.geometry import inverse, vec_from_pose
from dvo.model.flownet import DIV_FLOW
from dvo.model.network import Mode, VOOutput
from dvo.model.standardize import PoseStats

# FlowNet's weights of flow2 (finest, H/4) .. flow6 (coarsest, H/64) (Dosovitskiy et al. 2015).
FLOWNET_SCALE_WEIGHTS = (0.005, 0.01, 0.02, 0.08, 0.32)


def pose_error(pred: torch.Tensor, target: torch.Tensor, k: torch.Tensor) -> torch.Tensor:
    """`||p^ - p||_2 + k ||phi^ - phi||_2` per pose.

    Args:
        pred, target: (B, L, 6) pose vectors (translation, axis-angle).
        k: (B,) rotation weight.

    Returns:
        (B, L).
    """
    return (pred[..., :3] - target[..., :3]).norm(dim=-1) + k[:, None] * (pred[..., 3:] - target[..., 3:]).norm(dim=-1)


def vo_loss(
    out: VOOutput, rel_poses: torch.Tensor, poses: torch.Tensor, k: torch.Tensor | float
) -> dict[str, torch.Tensor]:
    """L_total = L_local + L_global, averaged over the batch.

        L_local  = 1/t sum_{i=1..t} ||p^_{i-1,i} - p_{i-1,i}|| + k ||phi^_{i-1,i} - phi_{i-1,i}||   (eq. 8)
        L_global = sum_{i=1..t} 1/i (||p^_{0,i} - p_{0,i}|| + k ||phi^_{0,i} - phi_{0,i}||)          (eq. 9)

    with t = T-1 and the ground-truth vectors `vec_from_pose` of the target matrices.

    Args:
        out: the network's output (rel_vec, abs_vec).
        rel_poses: (B, T-1, 4, 4) ground-truth `inv(T_{t-1}) @ T_t`.
        poses: (B, T, 4, 4) ground-truth poses; re-anchored at frame 0 (a no-op when `poses[:, 0] = I`).
        k: (B,) rotation weight of each sample (KITTI 100, TUM 1), or one number for all.

    Returns:
        dict(total=, local=, global_=) of scalars.
    """
    k = torch.as_tensor(k, dtype=out.rel_vec.dtype, device=out.rel_vec.device).expand(out.rel_vec.shape[0])
    abs_gt = vec_from_pose(inverse(poses[:, :1]) @ poses[:, 1:])
    local = pose_error(out.rel_vec, vec_from_pose(rel_poses), k).mean(1)
    i = torch.arange(1, abs_gt.shape[1] + 1, dtype=abs_gt.dtype, device=abs_gt.device)
    global_ = (pose_error(out.abs_vec, abs_gt, k) / i).sum(1)
    return {"total": (local + global_).mean(), "local": local.mean(), "global_": global_.mean()}


class LossKind(str, Enum):
    """Which VO loss trains the network."""

    PAPER = "paper"  # the default: L_local + L_global with plain norms and rotation weight k (Sec. 3.5)
    STANDARDIZED = "standardized"  # errors in units of the training split's spread


class Penalty(str, Enum):
    """Penalty of a standardised error."""

    MSE = "mse"
    HUBER = "huber"  # quadratic below 1 std, linear above


@dataclass
class LossWeights:
    """Weights of the standardised loss's terms.

    Attributes:
        local: Tracking's relative poses P_{t-1,t}.
        global_: the absolute poses P_{0,t} (Refining's; in `tracking` mode, the composed relative poses).
        implied: the relative poses implied by consecutive absolute poses, `inv(P_{0,t-1}) P_{0,t}`:
            what a trajectory chained from Refining's output moves per frame (not used in `tracking`
            mode, where it equals `local`).
    """

    local: float = 1.0
    global_: float = 1.0
    implied: float = 1.0


def _penalty(error: torch.Tensor, penalty: Penalty) -> torch.Tensor:
    """Mean penalty of standardised errors of any shape."""
    if penalty is Penalty.HUBER:
        return F.huber_loss(error, torch.zeros_like(error), delta=1.0)
    return error.square().mean()


def standardized_loss(
    out: VOOutput,
    rel_poses: torch.Tensor,
    poses: torch.Tensor,
    stats: PoseStats,
    mode: Mode,
    weights: LossWeights | None = None,
    penalty: Penalty | str = Penalty.MSE,
) -> dict[str, torch.Tensor]:
    """The standardised loss: each pose component's error divided by its spread in the training split.

        L_local   = mean_{t,c} ((p^_{t-1,t} - p_{t-1,t})_c / s^rel_c)^2
        L_global  = mean_{t,c} ((p^_{0,t} - p_{0,t})_c / s^abs_{t,c})^2
        L_implied = mean_{t,c} ((inv(P^_{0,t-1}) P^_{0,t} - p_{t-1,t})_c / s^rel_c)^2
        L         = w_local L_local + w_global L_global + w_implied L_implied

    over pose vectors (translation, axis-angle), with the spreads s of `stats`.

    Args:
        out: the network's output.
        rel_poses: (B, T-1, 4, 4) ground-truth `inv(T_{t-1}) @ T_t`.
        poses: (B, T, 4, 4) ground-truth poses (re-anchored at frame 0).
        stats: the network's target statistics.
        mode: the network's mode (`tracking` has no implied term).
        weights: the terms' weights (default all 1).
        penalty: "mse" or "huber".

    Returns:
        dict(total=, local=, global_=, implied=) of scalars.
    """
    weights, penalty = weights or LossWeights(), Penalty(penalty)
    rel_gt = vec_from_pose(rel_poses)
    abs_gt = vec_from_pose(inverse(poses[:, :1]) @ poses[:, 1:])
    local = _penalty((out.rel_vec - rel_gt) / stats.rel_std, penalty)
    global_ = _penalty(stats.abs_z(out.abs_vec) - stats.abs_z(abs_gt), penalty)
    implied = local.new_zeros(())
    if mode is not Mode.TRACKING:
        implied_vec = vec_from_pose(inverse(out.abs_poses[:, :-1]) @ out.abs_poses[:, 1:])
        implied = _penalty((implied_vec - rel_gt) / stats.rel_std, penalty)
    total = weights.local * local + weights.global_ * global_ + weights.implied * implied
    return {"total": total, "local": local, "global_": global_, "implied": implied}


def multiscale_epe(
    flows: list[torch.Tensor],
    target: torch.Tensor,
    weights: tuple[float, ...] = FLOWNET_SCALE_WEIGHTS,
    div_flow: float = DIV_FLOW,
) -> torch.Tensor:
    """FlowNet's training loss, as FlowNetPytorch's `multiscaleEPE`.

    The target flow (pixels) is divided by `div_flow` (the scale the network predicts at), resized to
    each prediction by area averaging, and the per-pixel end-point errors are summed over pixels and
    averaged over the batch, then weighted per scale.

    Args:
        flows: predictions flow2 .. flow6 (finest first), each (B, 2, h_s, w_s), divided by `div_flow`.
        target: (B, 2, H, W) ground-truth flow, pixels.
        weights: one per prediction, finest first.
        div_flow: FlowNet's 20.

    Returns:
        scalar.
    """
    if len(flows) != len(weights):
        raise ValueError(f"{len(flows)} flow predictions but {len(weights)} scale weights")
    target = target / div_flow
    loss = target.new_zeros(())
    for flow, weight in zip(flows, weights, strict=True):
        scaled = F.interpolate(target, flow.shape[-2:], mode="area")
        loss = loss + weight * (flow - scaled).norm(dim=1).sum() / flow.shape[0]
    return loss
