"""The pinhole camera and the renderer: intrinsics, pixel rays, per-box culling, exact ray casting, shading.

`render` casts one ray per pixel centre through the pinhole camera `K` at pose `T_w_c` (camera y down,
z forward, as KITTI) and shades the nearest hit with `dvo.render.textures`. Pixel `(u, v)` has its centre
at integer coordinates: its ray is `K^-1 [u, v, 1]`. `Render.depth` is the z of the hit in the camera
frame (`dvo.render.flow` turns it into exact optical flow).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import torch

from dvo.render.materials import Material, facade, foliage, ground
from dvo.render.scenes import RENDER_RANGE, Scene
from dvo.render.textures import _sky, _texture

SURFACE_EPS = 1e-4  # m; hits closer than this are ignored
LIGHT_DIRECTION = (0.0, 1.0, 0.5)  # direction the light travels (y down); x = 0 keeps mirror symmetry
AMBIENT = 0.55  # share of the shading that does not depend on the light


@dataclass
class Render:
    """One rendered frame: `image` (H, W, 3) float in [0, 1], `depth` (H, W) z in the camera frame (inf
    for sky), `box` (H, W) int64 index of the box hit (-1 for sky)."""

    image: torch.Tensor
    depth: torch.Tensor
    box: torch.Tensor


def default_intrinsics(size: tuple[int, int], focal_ratio: float) -> np.ndarray:
    """(3, 3) pinhole camera with fx = fy = focal_ratio * W and the principal point at the image centre."""
    H, W = size
    f = focal_ratio * W
    return np.array([[f, 0.0, (W - 1) / 2], [0.0, f, (H - 1) / 2], [0.0, 0.0, 1.0]])


def pixel_rays(K: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """(H*W, 3) camera-frame directions `K^-1 [u, v, 1]` of the pixel centres, row-major."""
    H, W = size
    v, u = torch.meshgrid(torch.arange(H, dtype=K.dtype), torch.arange(W, dtype=K.dtype), indexing="ij")
    pixels = torch.stack([u.reshape(-1), v.reshape(-1), torch.ones(H * W, dtype=K.dtype)], -1)
    return pixels @ torch.linalg.inv(K).T


def _visible(scene: Scene, origin: torch.Tensor, forward: torch.Tensor) -> torch.Tensor:
    """Indices of the boxes that may be hit: within range and not wholly behind the camera."""
    offset = scene.centers - origin
    radius = scene.half_sizes.norm(dim=-1)
    near = offset.norm(dim=-1) - radius < RENDER_RANGE
    ahead = offset @ forward > -radius
    return torch.nonzero((near & ahead) | scene.inside).squeeze(-1)


CORNER_SIGNS = torch.tensor(list(itertools.product((-1.0, 1.0), repeat=3)))  # (8, 3)
CULL_MARGIN = 1  # px added around a box's projected corners
CULL_MIN_Z = 1e-3  # m; a box with a corner nearer the camera plane is tested on every pixel


def _candidate_pixels(corners_c: torch.Tensor, K: torch.Tensor, size: tuple[int, int]) -> torch.Tensor | None:
    """Flat indices of the pixels whose rays may hit a box, from its corners in the camera frame (8, 3).

    A convex box wholly in front of the camera projects inside the convex hull of its corners, so only
    the pixel centres of their bounding rectangle (plus `CULL_MARGIN`) can see it: None means every
    pixel (a corner at or behind the camera plane), an empty tensor none (the box is out of view).
    """
    H, W = size
    z = corners_c[:, 2]
    if bool((z < CULL_MIN_Z).any()):
        return None
    u = K[0, 0] * corners_c[:, 0] / z + K[0, 2]
    v = K[1, 1] * corners_c[:, 1] / z + K[1, 2]
    u0, u1 = max(math.floor(u.min()) - CULL_MARGIN, 0), min(math.ceil(u.max()) + CULL_MARGIN, W - 1)
    v0, v1 = max(math.floor(v.min()) - CULL_MARGIN, 0), min(math.ceil(v.max()) + CULL_MARGIN, H - 1)
    if u0 > u1 or v0 > v1:
        return torch.empty(0, dtype=torch.long)
    rows, cols = torch.arange(v0, v1 + 1), torch.arange(u0, u1 + 1)
    return (rows[:, None] * W + cols[None, :]).reshape(-1)


def _local_directions(R_b: torch.Tensor, dirs: torch.Tensor) -> torch.Tensor:
    """World ray directions (P, 3) in the frame of a box rotated by R_b, (3, 3) or one per ray (P, 3, 3),
    with no component exactly 0 (the slab test divides by them)."""
    d = dirs @ R_b if R_b.dim() == 2 else (R_b * dirs[:, :, None]).sum(1)
    return torch.where(d.abs() < 1e-12, torch.full_like(d, 1e-12), d)


def _intersect(o_l: torch.Tensor, d_l: torch.Tensor, half: torch.Tensor,
               inside: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """Slab test of rays `o_l + t d_l` (origin (3,), directions (P, 3) in the box frame) against a box of
    half extents `half` (3,): the distance t of the surface seen (inf where missed; the far wall from
    inside a room) and the axis of the face hit, (P,) each."""
    t1, t2 = (-half - o_l) / d_l, (half - o_l) / d_l
    t_near, axis_near = torch.minimum(t1, t2).max(dim=-1)
    t_far, axis_far = torch.maximum(t1, t2).min(dim=-1)
    t_hit, axis = (t_far, axis_far) if inside else (t_near, axis_near)
    valid = (t_near <= t_far) & (t_hit > SURFACE_EPS)
    if inside:
        valid &= t_near <= SURFACE_EPS
    return torch.where(valid, t_hit, torch.full_like(t_hit, math.inf)), axis


def render(scene: Scene, T_w_c: torch.Tensor, K: torch.Tensor, size: tuple[int, int],
           textured: bool = True) -> Render:
    """Ray-cast one frame.

    Each box is tested only on the pixels its projection can cover (`_candidate_pixels`): a furnished
    room at 256x384 renders several times faster than testing every box on every pixel, with the same
    nearest hits (tests/test_data_synthetic.py checks them against that brute force).

    Args:
        scene: the boxes.
        T_w_c: (4, 4) camera-to-world pose.
        K: (3, 3) intrinsics for `size`.
        size: (H, W).
        textured: False renders every surface in its flat, shaded base colour.

    Returns:
        a `Render` of the frame.
    """
    H, W = size
    T = T_w_c.to(torch.float32)
    K = K.to(torch.float32)
    R_w_c, origin = T[:3, :3], T[:3, 3]
    rays_c = pixel_rays(K, size)
    z_per_length = 1 / rays_c.norm(dim=-1)
    dirs = (rays_c * z_per_length[:, None]) @ R_w_c.T  # (P, 3) unit
    boxes = _visible(scene, origin, R_w_c[:, 2])
    R_b = scene.rotations()[boxes]  # (k, 3, 3)
    o_l = torch.einsum("kji,kj->ki", R_b, origin - scene.centers[boxes])  # (k, 3)
    halves, inside = scene.half_sizes[boxes], scene.inside[boxes]
    corners_w = (halves[:, None] * CORNER_SIGNS) @ R_b.transpose(1, 2) + scene.centers[boxes][:, None]  # (k, 8, 3)
    corners_c = (corners_w - origin) @ R_w_c
    t_best = torch.full((H * W,), math.inf)
    slot = torch.zeros(H * W, dtype=torch.long)
    axis = torch.zeros(H * W, dtype=torch.long)
    for k in range(len(boxes)):
        pixels = None if inside[k] else _candidate_pixels(corners_c[k], K, size)
        if pixels is not None and not len(pixels):
            continue
        rays = dirs if pixels is None else dirs[pixels]
        t, face_axis = _intersect(o_l[k], _local_directions(R_b[k], rays), halves[k], bool(inside[k]))
        if pixels is None:
            nearer = t < t_best
            t_best, axis = torch.where(nearer, t, t_best), torch.where(nearer, face_axis, axis)
            slot = slot.masked_fill(nearer, k)
        else:
            nearer = t < t_best[pixels]
            chosen = pixels[nearer]
            t_best[chosen], slot[chosen], axis[chosen] = t[nearer], k, face_axis[nearer]
    hit = torch.isfinite(t_best)

    t_safe = torch.where(hit, t_best, torch.zeros_like(t_best))
    d_hit = _local_directions(R_b[slot], dirs)
    local = o_l[slot] + t_safe[:, None] * d_hit
    normal_sign = torch.sign(local.gather(1, axis[:, None]))[:, 0]
    normal_sign = torch.where(inside[slot], -normal_sign, normal_sign)
    normal_l = torch.nn.functional.one_hot(axis, 3).to(torch.float32) * normal_sign[:, None]
    normal_w = torch.einsum("pij,pj->pi", R_b[slot], normal_l)
    light = torch.tensor(LIGHT_DIRECTION)
    shade = AMBIENT + (1 - AMBIENT) * (-(normal_w @ (light / light.norm()))).clamp(0, 1)

    box_index = boxes[slot]
    if textured:
        keep = torch.tensor([[1, 2], [0, 2], [0, 1]])[axis]  # the two in-face axes of each hit
        uv = local.gather(1, keep)
        cosine = (dirs * normal_w).sum(-1).abs().clamp_min(0.1)
        footprint = t_safe.clamp_min(SURFACE_EPS) / K[0, 0].to(torch.float32) / cosine
        face = 2 * axis + (normal_sign > 0).long()
        salt = scene.seed * 7919 + box_index * 6 + face
        pattern = _texture(uv, footprint, salt, scene.texture_scale)
    else:
        pattern = torch.full_like(t_safe, 0.5)
    surface = scene.colors[box_index] * (0.3 + 1.4 * pattern[:, None])
    if textured and scene.materials is not None:
        surface = _materials(scene, surface, box_index, hit, origin + t_safe[:, None] * dirs, uv, footprint, salt)
    surface = surface * shade[:, None]
    image = torch.where(hit[:, None], surface, _sky(dirs)).clamp(0, 1)
    depth = torch.where(hit, t_best * z_per_length, torch.full_like(t_best, math.inf))
    return Render(image.reshape(H, W, 3), depth.reshape(H, W), torch.where(hit, box_index, -1).reshape(H, W))


def _materials(scene: Scene, painted: torch.Tensor, box_index: torch.Tensor, hit: torch.Tensor,
               points: torch.Tensor, uv: torch.Tensor, footprint: torch.Tensor, salt: torch.Tensor) -> torch.Tensor:
    """(P, 3) albedo of the hits: `painted` where the box is `PAINTED`, its material's look elsewhere.

    points: (P, 3) world positions of the hits; uv, footprint, salt: as `texture` takes them.
    """
    assert scene.materials is not None  # `render` calls it for scenes with materials
    material = torch.where(hit, scene.materials[box_index], -1)
    out = painted.clone()
    for kind in (Material.GROUND, Material.FACADE, Material.FOLIAGE):
        at = torch.nonzero(material == kind).squeeze(-1)
        if not len(at):
            continue
        if kind is Material.GROUND and scene.road is not None:
            out[at] = ground(points[at][:, [0, 2]], footprint[at], scene.road, salt[at])
        elif kind is Material.FACADE:
            out[at] = facade(scene.colors[box_index[at]], uv[at], footprint[at], salt[at])
        elif kind is Material.FOLIAGE:
            out[at] = foliage(scene.colors[box_index[at]], uv[at], footprint[at], salt[at])
    return out


def to_uint8(image: torch.Tensor) -> np.ndarray:
    """(H, W, 3) float in [0, 1] -> uint8 array."""
    return (image * 255 + 0.5).clamp(0, 255).to(torch.uint8).numpy()
