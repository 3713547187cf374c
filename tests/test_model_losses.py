"""Losses against hand computations."""

import math

import torch

from dvo.geometry import pose_from_vec, vec_from_pose
from dvo.model.losses import multiscale_epe, vo_loss
from dvo.model.network import VOOutput


def test_vo_loss_by_hand() -> None:
    # One window of T = 3, two samples with k = 100 and 1.
    rel_gt = torch.zeros(2, 2, 6)
    rel_gt[..., 2] = 1.0
    rel_pred = rel_gt.clone()
    rel_pred[:, 0, 0] += 3.0  # translation error 3 on pair 1
    rel_pred[:, 1, 3] += 0.01  # rotation error 0.01 rad on pair 2
    abs_gt = torch.zeros(2, 2, 6)
    abs_gt[:, 0, 2], abs_gt[:, 1, 2] = 1.0, 2.0
    abs_pred = abs_gt.clone()
    abs_pred[:, 0, 1] += 4.0  # 4 m at i = 1
    abs_pred[:, 1, 5] += 0.02  # 0.02 rad at i = 2
    poses = torch.cat([torch.eye(4).expand(2, 1, 4, 4), pose_from_vec(abs_gt)], 1)
    out = VOOutput(rel_pred, pose_from_vec(rel_pred), abs_pred, torch.cat([poses[:, :1], pose_from_vec(abs_pred)], 1))
    k = torch.tensor([100.0, 1.0])
    loss = vo_loss(out, pose_from_vec(rel_gt), poses, k)
    local = [(3 + 100 * 0.01) / 2, (3 + 0.01) / 2]
    global_ = [4 + 100 * 0.02 / 2, 4 + 0.02 / 2]
    torch.testing.assert_close(loss["local"], torch.tensor(sum(local) / 2))
    torch.testing.assert_close(loss["global_"], torch.tensor(sum(global_) / 2))
    torch.testing.assert_close(loss["total"], torch.tensor((sum(local) + sum(global_)) / 2))


def test_vo_loss_reanchors_poses_and_is_zero_when_exact() -> None:
    abs_gt = torch.randn(1, 3, 6) * 0.3
    poses = torch.cat([torch.eye(4)[None, None], pose_from_vec(abs_gt)], 1)
    rel = torch.linalg.inv(poses[:, :-1]) @ poses[:, 1:]
    out = VOOutput(vec_from_pose(rel), rel, abs_gt, poses)
    world = pose_from_vec(torch.tensor([[1.0, 2.0, 3.0, 0.1, 0.2, 0.3]]))[:, None]
    loss = vo_loss(out, rel, world @ poses, 100.0)
    assert loss["total"].item() < 1e-4


def test_multiscale_epe_by_hand() -> None:
    target = torch.zeros(2, 2, 64, 64)
    target[:, 0] = 20.0  # 20 px to the right: 1.0 in FlowNet's units
    flows = [torch.zeros(2, 2, 64 // 2**s, 64 // 2**s) for s in range(2, 7)]
    loss = multiscale_epe(flows, target)
    weights = (0.005, 0.01, 0.02, 0.08, 0.32)
    expected = sum(w * (64 // 2**s) ** 2 * 1.0 for w, s in zip(weights, range(2, 7), strict=True))
    assert math.isclose(loss.item(), expected, rel_tol=1e-6)
    exact = [torch.ones_like(f) * torch.tensor([1.0, 0.0]).view(1, 2, 1, 1) for f in flows]
    assert multiscale_epe(exact, target).item() == 0.0
