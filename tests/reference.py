"""Test-only references: the official tools' algorithms, and brute-force ray casting; shared by the test modules."""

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


def nearest_boxes(scene, T_w_c, K, size):
    """Brute-force ray casting: every box tested on every pixel's ray (slab test), the nearest hit kept.

    Returns (box (H, W) int64, -1 where no box is hit; depth (H, W), z of the hit in the camera frame)."""
    import torch

    H, W = size
    T, K = T_w_c.to(torch.float32), K.to(torch.float32)
    v, u = torch.meshgrid(torch.arange(H, dtype=torch.float32), torch.arange(W, dtype=torch.float32), indexing="ij")
    rays = torch.stack([u.reshape(-1), v.reshape(-1), torch.ones(H * W)], -1) @ torch.linalg.inv(K).T
    dirs = rays / rays.norm(dim=-1, keepdim=True) @ T[:3, :3].T
    R = scene.rotations()
    o = torch.einsum("kji,kj->ki", R, T[:3, 3] - scene.centers)[:, None]
    d = torch.einsum("kji,pj->kpi", R, dirs)
    d = torch.where(d.abs() < 1e-12, torch.full_like(d, 1e-12), d)
    half = scene.half_sizes[:, None]
    t1, t2 = (-half - o) / d, (half - o) / d
    t_near, t_far = torch.minimum(t1, t2).amax(-1), torch.maximum(t1, t2).amin(-1)
    inside = scene.inside[:, None]
    t = torch.where(inside, t_far, t_near)
    valid = (t_near <= t_far) & (t > 1e-4) & (~inside | (t_near <= 1e-4))
    t = torch.where(valid, t, torch.full_like(t, float("inf")))
    best, box = t.min(0)
    hit = torch.isfinite(best)
    z = best * (rays[:, 2] / rays.norm(dim=-1))
    return torch.where(hit, box, -1).reshape(H, W), torch.where(hit, z, float("inf")).reshape(H, W)


def kornia_jitter(images, brightness, contrast, saturation, hue):
    """kornia.enhance's four photometric adjustments in turn, each over the whole batch (N, 3, H, W): what
    `dvo.data.augment.photometric` computes in one pass."""
    import kornia.enhance as KE

    x = KE.adjust_contrast(KE.adjust_brightness(images, brightness), contrast)
    return KE.adjust_hue(KE.adjust_saturation(x, saturation), hue)
