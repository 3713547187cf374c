"""Losses: the paper's L_local + L_global (Sec. 3.5) and FlowNetS's multi-scale EPE for pretraining."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from dvo.geometry import inverse, vec_from_pose
from dvo.model.flownet import DIV_FLOW
from dvo.model.network import VOOutput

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
