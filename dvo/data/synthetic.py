"""Synthetic visual odometry data: textured box scenes, exact ray casting, car-like and hand-held motion.

A scene is a set of oriented boxes (yaw about the vertical axis): the ground and a room are boxes too,
seen from outside (street) or from inside (room). `render` casts one ray per pixel centre through the
pinhole camera `K` at pose `T_w_c` (camera y down, z forward, as KITTI) and shades the nearest hit with
procedural value noise and a checker pattern whose octaves fade out below the pixel footprint, so the
frames carry trackable features without aliasing. Pixel `(u, v)` has its centre at integer coordinates:
its ray is `K^-1 [u, v, 1]`. Everything is deterministic given the seed.

`Render.depth` is the z of the hit in the camera frame, so `optical_flow` turns it and the relative pose
of two frames into their exact flow, and `generate_flow` writes FlyingChairs-like pairs (`dvo synth --flow`).
"""

from __future__ import annotations

import ctypes
import itertools
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from dvo.data.chairs import (
    DATA_DIR,
    IMAGE_SUFFIXES,
    PAIR_DIGITS,
    SPLIT_CODES,
    pair_paths,
    write_pair,
    write_split,
)
from dvo.data.images import write_rgb
from dvo.datasets import SYNTHETIC_LAYOUTS, synthetic_layout
from dvo.errors import ConfigError
from dvo.geometry import euler_to_rotmat, inverse, make_pose
from dvo.trajectory import Trajectory, write_kitti, write_tum

CAMERA_HEIGHT = 1.65  # m above the ground, as KITTI's left camera
KITTI_RATE = 10.0  # Hz
TUM_RATE = 30.0  # Hz
MAX_CAR_SPEED = 25.0  # m/s
CAR_ACCELERATION = 3.0  # m/s^2, the most the speed changes per second
TURN_SPEED = 10.0  # m/s, the most a car drives through a turn
KITTI_FOCAL_RATIO = 0.577  # fx / W of KITTI's cameras (707 px at 1226 px)
TUM_FOCAL_RATIO = 0.82  # fx / W of TUM's Kinect (525 px at 640 px)
RENDER_RANGE = 120.0  # m; boxes beyond it are not intersected
SURFACE_EPS = 1e-4  # m; hits closer than this are ignored
LIGHT_DIRECTION = (0.0, 1.0, 0.5)  # direction the light travels (y down); x = 0 keeps mirror symmetry
AMBIENT = 0.55  # share of the shading that does not depend on the light
SKY_TOP = (0.55, 0.7, 0.95)
SKY_HORIZON = (0.9, 0.92, 0.95)
NOISE_OCTAVES = ((2.0, 0.45), (0.5, 0.35), (0.125, 0.2))  # (cell size in m, amplitude) outdoors
CHECKER_CELL = 1.0  # m, outdoors
CHECKER_AMPLITUDE = 0.25
INDOOR_SCALE = 0.2  # texture cells are this much smaller in rooms, seen from 1-4 m
_HASH_MASK = 0x7FFFFFFF


@dataclass
class Scene:
    """Oriented boxes, as tensors.

    Args:
        centers: (K, 3) box centres in world coordinates (m).
        half_sizes: (K, 3) half extents along the box axes.
        yaws: (K,) rotation of each box about the world y axis (rad).
        colors: (K, 3) base RGB colour in [0, 1].
        inside: (K,) bool, True for a box seen from inside (a room).
        texture_scale: multiplier of the texture cell sizes.
        seed: seeds the texture hashes.
    """

    centers: torch.Tensor
    half_sizes: torch.Tensor
    yaws: torch.Tensor
    colors: torch.Tensor
    inside: torch.Tensor
    texture_scale: float = 1.0
    seed: int = 0

    def rotations(self) -> torch.Tensor:
        """(K, 3, 3) box-to-world rotations."""
        angles = torch.stack([torch.zeros_like(self.yaws), self.yaws, torch.zeros_like(self.yaws)], -1)
        return euler_to_rotmat(angles, "xyz")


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


def _hash(ix: torch.Tensor, iy: torch.Tensor, salt: torch.Tensor) -> torch.Tensor:
    """Integer lattice hash -> float in [0, 1); all inputs int64 of one shape."""
    x = (ix * 374761393 + iy * 668265263 + salt * 2246822519) & _HASH_MASK
    x = ((x ^ (x >> 13)) * 1274126177) & _HASH_MASK
    x = x ^ (x >> 16)
    return (x & 0xFFFFFF).to(torch.float32) / float(1 << 24)


def _value_noise(uv: torch.Tensor, cell: float, salt: torch.Tensor) -> torch.Tensor:
    """Smooth value noise in [0, 1). uv: (P, 2) metres; salt: (P,) int64. Returns (P,)."""
    g = uv / cell
    i = torch.floor(g)
    f = g - i
    f = f * f * (3 - 2 * f)
    ix, iy = i[:, 0].long(), i[:, 1].long()
    n00, n10 = _hash(ix, iy, salt), _hash(ix + 1, iy, salt)
    n01, n11 = _hash(ix, iy + 1, salt), _hash(ix + 1, iy + 1, salt)
    fx, fy = f[:, 0], f[:, 1]
    return (n00 * (1 - fx) + n10 * fx) * (1 - fy) + (n01 * (1 - fx) + n11 * fx) * fy


def _texture(uv: torch.Tensor, footprint: torch.Tensor, salt: torch.Tensor, scale: float) -> torch.Tensor:
    """Texture intensity in [0, 1] around 0.5; octaves finer than twice the footprint fade out.

    uv: (P, 2) surface coordinates (m); footprint: (P,) size of a pixel on the surface (m); salt: (P,).
    """
    value = torch.full_like(footprint, 0.5)
    for cell, amplitude in NOISE_OCTAVES:
        weight = (cell * scale / (2 * footprint) - 1).clamp(0, 1)
        value = value + weight * amplitude * (_value_noise(uv, cell * scale, salt) - 0.5)
    checker_cell = CHECKER_CELL * scale
    weight = (checker_cell / (2 * footprint) - 1).clamp(0, 1)
    parity = (torch.floor(uv[:, 0] / checker_cell) + torch.floor(uv[:, 1] / checker_cell)) % 2
    return (value + weight * CHECKER_AMPLITUDE * (parity - 0.5)).clamp(0, 1)


def _sky(directions: torch.Tensor) -> torch.Tensor:
    """(P, 3) world ray directions -> (P, 3) colours depending on elevation only."""
    up = (-directions[:, 1]).clamp(0, 1)[:, None]
    top = torch.tensor(SKY_TOP, dtype=directions.dtype)
    horizon = torch.tensor(SKY_HORIZON, dtype=directions.dtype)
    return horizon + (top - horizon) * up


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
    surface = scene.colors[box_index] * (0.3 + 1.4 * pattern[:, None]) * shade[:, None]
    image = torch.where(hit[:, None], surface, _sky(dirs)).clamp(0, 1)
    depth = torch.where(hit, t_best * z_per_length, torch.full_like(t_best, math.inf))
    return Render(image.reshape(H, W, 3), depth.reshape(H, W), torch.where(hit, box_index, -1).reshape(H, W))


def to_uint8(image: torch.Tensor) -> np.ndarray:
    """(H, W, 3) float in [0, 1] -> uint8 array."""
    return (image * 255 + 0.5).clamp(0, 255).to(torch.uint8).numpy()


# ---------------------------------------------------------------------------------------------- motion


def _smooth(rng: np.random.Generator, n: int, span: int, scale: float) -> np.ndarray:
    """(n,) zero-mean random signal smoothed over about `span` samples, std about `scale`."""
    noise = rng.standard_normal(n + 4 * span)
    kernel = np.exp(-0.5 * (np.arange(-2 * span, 2 * span + 1) / span) ** 2)
    signal = np.convolve(noise, kernel / np.sqrt((kernel**2).sum()), mode="valid")[:n]
    return scale * signal


def _poses(positions: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(N, 3) positions and (N, 3) x-y-z Euler angles -> (N, 4, 4) float64 camera-to-world poses."""
    R = euler_to_rotmat(torch.from_numpy(angles), "xyz")
    return make_pose(R, torch.from_numpy(positions)).numpy()


def car_motion(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Car-like trajectory at 10 Hz: speeds up to 25 m/s, straight stretches and turns of 30-90 degrees,
    small pitch and roll. Returns poses (n, 4, 4) float64 (first pose = identity) and timestamps (n,)."""
    dt = 1 / KITTI_RATE
    speed = np.empty(n)
    yaw_rate = np.zeros(n)
    limit = np.full(n, MAX_CAR_SPEED)
    start = 0
    while start < n:
        length = int(rng.integers(30, 90))
        if rng.random() < 0.5:  # a turn over part of the segment
            duration = int(rng.integers(20, 50))
            angle = math.radians(rng.uniform(30, 90)) * rng.choice([-1, 1])
            lo = start + int(rng.integers(0, max(1, length - duration)))
            profile = np.sin(np.linspace(0, math.pi, duration)) ** 2
            yaw_rate[lo : lo + duration] = (angle * profile / (profile.sum() * dt))[: max(0, n - lo)]
            limit[max(0, lo - 20) : lo + duration] = TURN_SPEED
        target = rng.uniform(3, MAX_CAR_SPEED)
        for i in range(start, min(n, start + length)):
            previous = speed[i - 1] if i else target
            goal = min(target, limit[i])
            speed[i] = previous + np.clip(goal - previous, -CAR_ACCELERATION * dt, CAR_ACCELERATION * dt)
        start += length
    yaw = np.concatenate([[0.0], np.cumsum(yaw_rate[:-1] * dt)])
    steps = speed[:-1, None] * dt * np.stack([np.sin(yaw[:-1]), np.zeros(n - 1), np.cos(yaw[:-1])], -1)
    positions = np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    wobble = math.radians(0.5)
    angles = np.stack([_smooth(rng, n, 10, wobble), yaw, _smooth(rng, n, 10, wobble)], -1)
    angles[0] = 0
    angles[:, 0] -= angles[0, 0]
    poses = _poses(positions, angles)
    return poses, np.arange(n) * dt


def handheld_motion(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Hand-held trajectory at about 30 Hz: smooth 6-DoF motion inside a room with occasional abrupt
    jumps (a few cm and degrees within two frames). Returns poses (n, 4, 4) float64 and timestamps (n,)."""
    span = int(TUM_RATE)
    jumps = rng.random(n) < 1 / 100
    jump_t = np.cumsum(jumps[:, None] * rng.uniform(-0.1, 0.1, (n, 3)), axis=0)
    jump_r = np.cumsum(jumps[:, None] * np.radians(rng.uniform(-8, 8, (n, 3))), axis=0)
    positions = np.stack([_smooth(rng, n, span, 0.5), _smooth(rng, n, span, 0.15), _smooth(rng, n, span, 0.5)], -1)
    angles = np.stack([_smooth(rng, n, span, math.radians(10)), _smooth(rng, n, 2 * span, math.radians(40)),
                       _smooth(rng, n, span, math.radians(8))], -1)
    positions, angles = positions + jump_t, angles + jump_r
    jitter = rng.uniform(-0.002, 0.002, n)
    timestamps = np.arange(n) / TUM_RATE + jitter - jitter[0]
    return _poses(positions - positions[0], angles), timestamps


# ---------------------------------------------------------------------------------------------- scenes


def _scene(boxes: list[tuple], texture_scale: float, seed: int) -> Scene:
    """Scene from rows (center, half_size, yaw, color, inside)."""
    centers, halves, yaws, colors, inside = zip(*boxes, strict=True)
    return Scene(torch.tensor(np.array(centers), dtype=torch.float32),
                 torch.tensor(np.array(halves), dtype=torch.float32),
                 torch.tensor(yaws, dtype=torch.float32), torch.tensor(np.array(colors), dtype=torch.float32),
                 torch.tensor(inside), texture_scale, seed)


def _clear_of(path: np.ndarray, center: np.ndarray, radius: float, clearance: float) -> bool:
    """True when no point of `path` (M, 3) comes within `radius + clearance` of `center` in x-z."""
    gap = np.linalg.norm((path - center)[:, [0, 2]], axis=-1)
    return bool(gap.min() > radius + clearance)


def street_scene(poses: np.ndarray, rng: np.random.Generator, seed: int) -> Scene:
    """Ground, buildings lining both sides of the path and parked boxes, kept clear of the path."""
    path = poses[:, :3, 3]
    lo, hi = path.min(0) - RENDER_RANGE, path.max(0) + RENDER_RANGE
    middle = (lo + hi) / 2
    ground = ((middle[0], CAMERA_HEIGHT + 0.5, middle[2]), ((hi - lo)[0] / 2, 0.5, (hi - lo)[2] / 2), 0.0,
              (0.45, 0.45, 0.42), False)
    boxes: list[tuple] = [ground]
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=-1))])
    for s in np.arange(0, arc[-1] + 1e-9, 9.0):
        i = int(np.searchsorted(arc, s))
        heading = math.atan2(poses[i, 0, 2], poses[i, 2, 2])
        side_axis = np.array([math.cos(heading), 0.0, -math.sin(heading)])
        for side in (-1, 1):
            if rng.random() < 0.15:
                continue
            half = np.array([rng.uniform(2, 6), rng.uniform(2, 8), rng.uniform(3, 5)])
            small = rng.random() < 0.3
            if small:  # a parked vehicle or a kiosk near the kerb
                half = np.array([rng.uniform(0.8, 1.2), rng.uniform(0.6, 1.0), rng.uniform(1.5, 2.5)])
            offset = (4.5 if small else rng.uniform(7, 12)) + half[0]
            center = path[i] + side * offset * side_axis
            center[1] = CAMERA_HEIGHT - half[1]
            if _clear_of(path, center, float(np.hypot(half[0], half[2])), 2.0):
                boxes.append((center, half, heading, rng.uniform(0.25, 0.95, 3), False))
    return _scene(boxes, 1.0, seed)


ROOM_OBJECTS = 14  # furniture-like boxes of a hand-held room


def room_scene(poses: np.ndarray, rng: np.random.Generator, seed: int, n_boxes: int = ROOM_OBJECTS) -> Scene:
    """A room around the path with `n_boxes` furniture-like boxes kept clear of it (fewer where they do not fit)."""
    path = poses[:, :3, 3]
    lo, hi = path.min(0) - np.array([2.5, 1.2, 2.5]), path.max(0) + np.array([2.5, 1.2, 2.5])
    room = ((lo + hi) / 2, (hi - lo) / 2, 0.0, (0.8, 0.75, 0.65), True)
    boxes: list[tuple] = [room]
    for _ in range(4 * n_boxes):
        if len(boxes) > n_boxes:
            break
        half = rng.uniform(0.15, 0.6, 3)
        center = rng.uniform(lo + half, hi - half)
        if rng.random() < 0.6:  # standing on the floor
            center[1] = hi[1] - half[1]
        if _clear_of(path, center, float(np.linalg.norm(half)), 0.4):
            boxes.append((center, half, rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 0.95, 3), False))
    return _scene(boxes, INDOOR_SCALE, seed)


MOTIONS = {"car": (car_motion, street_scene, KITTI_FOCAL_RATIO),
           "handheld": (handheld_motion, room_scene, TUM_FOCAL_RATIO)}


@dataclass
class SyntheticSequence:
    """A generated sequence: `scene`, `poses` (N, 4, 4) float64, `timestamps` (N,), `intrinsics` (3, 3),
    `size` (H, W) and `textured` (N,) bool (False inside the texture-less stretch)."""

    scene: Scene
    poses: np.ndarray
    timestamps: np.ndarray
    intrinsics: np.ndarray
    size: tuple[int, int]
    textured: np.ndarray

    def frames(self):
        """Yield the (H, W, 3) uint8 frames in order."""
        K = torch.from_numpy(self.intrinsics)
        for T, textured in zip(self.poses, self.textured, strict=True):
            yield to_uint8(render(self.scene, torch.from_numpy(T), K, self.size, bool(textured)).image)


def make_sequence(frames: int, size: tuple[int, int], motion: str, seed: int,
                  textureless_fraction: float = 0.0, room_objects: int | None = None,
                  render_step: int = 1) -> SyntheticSequence:
    """Generate one sequence (motion, scene, intrinsics, texture-less stretch) from `seed`.

    Args:
        frames: number of frames of the motion N.
        size: (H, W).
        motion: "car" (street, 10 Hz) or "handheld" (room, about 30 Hz).
        seed: all randomness derives from it.
        textureless_fraction: share of the frames, one contiguous stretch, rendered in flat colours.
        room_objects: furniture boxes of a hand-held room (default `ROOM_OBJECTS`); more boxes, more depth
            edges in view (a room's walls alone are nearly planar: translation looks like rotation).
        render_step: keep every `render_step`-th frame (0, k, 2k, ...) of the N: the frames a reader with
            `frame_step` k takes from the full sequence, the same scene and stretch, ceil(N / k) frames.

    Raises:
        ConfigError: `room_objects` for a motion whose scene is not a room, or below 0; `render_step` < 1.
    """
    move, build, focal_ratio = MOTIONS[motion]
    if room_objects is not None and build is not room_scene:
        raise ConfigError(f"room_objects counts the furniture of the hand-held rooms; the {motion} motion's scene "
                          "is not a room")
    if room_objects is not None and room_objects < 0:
        raise ConfigError(f"room_objects must be >= 0, got {room_objects}")
    if render_step < 1:
        raise ConfigError(f"render_step must be >= 1, got {render_step}")
    rng = np.random.default_rng(seed)
    poses, timestamps = move(frames, rng)
    scene = build(poses, rng, seed) if room_objects is None else room_scene(poses, rng, seed, room_objects)
    textured = np.ones(frames, dtype=bool)
    stretch = round(textureless_fraction * frames)
    if stretch:
        first = int(rng.integers(0, frames - stretch + 1))
        textured[first : first + stretch] = False
    kept = slice(None, None, render_step)
    return SyntheticSequence(scene, poses[kept], timestamps[kept], default_intrinsics(size, focal_ratio), size,
                             textured[kept])


# ---------------------------------------------------------------------------------------------- writers

STEREO_BASELINE = 0.54  # m, KITTI's, for the P1 / P3 rows of calib.txt
TUM_EPOCH = 1_600_000_000.0  # s, first timestamp of synthetic TUM sequences (TUM stamps are Unix times)
TUM_SEQUENCE_GAP = 10_000.0  # s between the epochs of consecutive synthetic TUM sequences
STAMP_DECIMALS = 6  # as TUM's file names
SEED_STRIDE = 1000  # sequence i of seed s uses seed s * SEED_STRIDE + i
LAYOUTS = SYNTHETIC_LAYOUTS  # `dvo synth --layout`: the datasets of `dvo.datasets` with a synthetic layout


def _calib_rows(K: np.ndarray) -> str:
    """KITTI `calib.txt` text: P0..P3 (P1, P3 shifted by the stereo baseline) and Tr, labelled."""
    left = np.hstack([K, np.zeros((3, 1))])
    right = left.copy()
    right[0, 3] = -K[0, 0] * STEREO_BASELINE
    rows = {"P0": left, "P1": right, "P2": left, "P3": right, "Tr": np.eye(4)[:3]}
    return "".join(f"{label}: {' '.join(f'{v:.12e}' for v in m.reshape(-1))}\n" for label, m in rows.items())


def write_kitti_sequence(root: Path, name: str, sequence: SyntheticSequence) -> Path:
    """Write `root/sequences/<name>/{image_2/NNNNNN.png, times.txt, calib.txt}` and `root/poses/<name>.txt`."""
    folder = root / "sequences" / name
    for index, frame in enumerate(sequence.frames()):
        write_rgb(folder / "image_2" / f"{index:06d}.png", frame)
    (folder / "times.txt").write_text("".join(f"{t:.6e}\n" for t in sequence.timestamps))
    (folder / "calib.txt").write_text(_calib_rows(sequence.intrinsics))
    (root / "poses").mkdir(parents=True, exist_ok=True)
    write_kitti(root / "poses" / f"{name}.txt", Trajectory(torch.from_numpy(sequence.poses)))
    return folder


def write_tum_sequence(root: Path, name: str, sequence: SyntheticSequence, epoch: float) -> Path:
    """Write `root/rgbd_dataset_synth_<name>/{rgb.txt, rgb/<stamp>.png, groundtruth.txt, calibration.txt}`."""
    folder = root / f"rgbd_dataset_synth_{name}"
    stamps = np.round(epoch + sequence.timestamps, STAMP_DECIMALS)
    lines = ["# color images", f"# file: 'rgbd_dataset_synth_{name}' (dvo synth)", "# timestamp filename"]
    for stamp, frame in zip(stamps, sequence.frames(), strict=True):
        file = f"rgb/{stamp:.{STAMP_DECIMALS}f}.png"
        write_rgb(folder / file, frame)
        lines.append(f"{stamp:.{STAMP_DECIMALS}f} {file}")
    (folder / "rgb.txt").write_text("\n".join(lines) + "\n")
    write_tum(folder / "groundtruth.txt", Trajectory(torch.from_numpy(sequence.poses), torch.from_numpy(stamps)))
    K = sequence.intrinsics
    (folder / "calibration.txt").write_text(f"{K[0, 0]:.9g} {K[1, 1]:.9g} {K[0, 2]:.9g} {K[1, 2]:.9g}\n")
    return folder


def generate(out: str | Path, layout: str, sequences: int, frames: int, size: tuple[int, int], seed: int,
             motion: str, textureless_fraction: float = 0.0, workers: int | None = None,
             force: bool = False, room_objects: int | None = None, resume: bool = False,
             render_step: int = 1) -> list[Path]:
    """Render `sequences` sequences of `frames` frames into `out` in the KITTI or TUM layout.

    Sequence i is named `NN` = `i:02d` and uses seed `seed * SEED_STRIDE + i`; `room_objects`, `render_step`
    (write every k-th frame only): see `make_sequence`. Returns the folders written by this call.
    While it runs, `out/.rendered/` holds its settings and a mark for each sequence written (removed when all
    are). With `resume`, an `out` that an interrupted `generate` left keeps the sequences it marked and the
    others are rendered again; an `out` without marks is treated as without `resume`.
    Each sequence renders on one torch thread: the per-frame tensors are small, and on a loaded machine
    several threads spend far more time synchronising than computing (measured 20x slower on 2 busy
    cores). Sequences render in parallel in `workers` processes (default: one per core, at most one per
    sequence); the output does not depend on the count.

    Raises:
        ConfigError: `out` is a file, or a non-empty folder and not `force` (`check_out`).
    """
    out = Path(out)
    settings = {"layout": layout, "sequences": sequences, "frames": frames, "size": list(size), "seed": seed,
                "motion": motion, "textureless_fraction": textureless_fraction, "room_objects": room_objects,
                "render_step": render_step}
    record = out / RENDERED_DIR / SETTINGS_FILE
    if resume and record.is_file():
        _check_resumed(record, settings)
    else:
        if resume and not force and out.is_dir() and any(out.iterdir()):
            raise ConfigError(f"{out}: no interrupted render to resume there (no {RENDERED_DIR}/{SETTINGS_FILE}: "
                              "finished, or not written by dvo synth)")
        check_out(out, force)
        shutil.rmtree(record.parent, ignore_errors=True)  # marks of another render into a forced `out`
        record.parent.mkdir(parents=True)
        record.write_text(json.dumps(settings))
    jobs = [(out, layout, i, frames, tuple(size), motion, seed * SEED_STRIDE + i, textureless_fraction, room_objects,
             render_step) for i in range(sequences) if not _rendered(out, i).is_file()]
    workers = min(len(jobs), workers or os.cpu_count() or 1)
    if workers <= 1:
        folders = [_render_job(job) for job in jobs]
    else:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_end_with_parent, initargs=(os.getpid(),)) as pool:
            folders = list(pool.map(_render_job, jobs))
    shutil.rmtree(out / RENDERED_DIR, ignore_errors=True)
    return folders


RENDERED_DIR = ".rendered"  # `generate`'s settings and marks of the sequences written, while it runs
SETTINGS_FILE = "settings.json"
SETTING_DEFAULTS = {"render_step": 1}  # settings that renders of earlier versions did not record


def _check_resumed(record: Path, settings: dict) -> None:
    """Refuse to resume a `generate` into a folder that one with other settings left."""
    try:
        before = json.loads(record.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(f"{record}: unreadable settings of an interrupted render ({err})") from None
    changed = sorted(key for key in settings if before.get(key, SETTING_DEFAULTS.get(key)) != settings[key])
    if changed:
        raise ConfigError(f"{record.parent.parent}: an interrupted render with other settings is there "
                          f"({', '.join(f'{k} {before.get(k)} -> {settings[k]}' for k in changed)}); "
                          "render elsewhere, or --force without resuming")


def _rendered(out: Path, i: int) -> Path:
    """The mark of `generate`'s sequence i in `out`, written once the sequence is."""
    return out / RENDERED_DIR / f"{i}"


PR_SET_PDEATHSIG = 1  # prctl(2): the signal this process gets when the thread that started it ends


def _end_with_parent(parent: int) -> None:
    """Render workers' initializer: end when `parent`, the process that started them, ends however it ends (a
    `dvo fit` or `dvo synth` stopped with SIGTERM or SIGKILL mid-render), instead of waiting for jobs forever.
    Linux: the kernel sends the worker SIGTERM (`PR_SET_PDEATHSIG`); elsewhere nothing is set up."""
    if not sys.platform.startswith("linux"):
        return
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # it ended before the line above
        os._exit(1)


def _render_job(job: tuple) -> Path:
    """Render, write and mark one sequence of `generate`: (out, layout, i, frames, size, motion, seed, fraction,
    room_objects, render_step)."""
    out, layout, i, frames, size, motion, seed, fraction, room_objects, render_step = job
    with _one_thread():
        sequence = make_sequence(frames, size, motion, seed, fraction, room_objects, render_step)
        folder = _write(out, layout, i, sequence)
    _rendered(out, i).touch()  # `generate` made the folder before the first job
    return folder


@contextmanager
def _one_thread() -> Iterator[None]:
    """Run the block on one torch thread (see `generate`), restoring the thread count after it."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def _write(out: Path, layout: str, i: int, sequence: SyntheticSequence) -> Path:
    """Write sequence number i in `layout`."""
    return synthetic_layout(layout).write(out, i, sequence)


# ---------------------------------------------------------------------------------------------- optical flow

OCCLUSION_TOLERANCE = 0.01  # relative depth margin of the occlusion test of `flow_mask`


def _flow_target(depth: torch.Tensor, K: torch.Tensor, T_1_2: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Where the pixels of frame 1 land in frame 2, float64.

    Returns:
        positions (2, H, W) (u, v) in frame 2, NaN where the point (for sky, the direction) lies on or
        behind the image plane of camera 2; depths (H, W), z in camera 2 (inf for sky, <= 0 or NaN behind).
    """
    H, W = depth.shape
    K, T = K.to(torch.float64), T_1_2.to(torch.float64)
    rays = pixel_rays(K, (H, W))
    rays = rays / rays[:, 2:]  # z = 1, so that depth * ray is the point
    inverse_depth = 1 / depth.to(torch.float64).reshape(-1)  # 0 for sky: a point at infinity
    R_2_1 = T[:3, :3].T
    # X_2 = R_2_1 (depth * ray - t_1_2) = depth * (R_2_1 ray - R_2_1 t_1_2 / depth), projected without depth
    direction = rays @ R_2_1.T - inverse_depth[:, None] * (R_2_1 @ T[:3, 3])
    projected = direction @ K.T
    ahead = direction[:, 2:] > 0
    positions = torch.where(ahead, projected[:, :2] / projected[:, 2:], torch.full_like(projected[:, :2], math.nan))
    depth_2 = depth.to(torch.float64).reshape(-1) * direction[:, 2]
    return positions.T.reshape(2, H, W), depth_2.reshape(H, W)


def _pixel_grid(size: tuple[int, int] | torch.Size) -> torch.Tensor:
    """(2, H, W) float64 (u, v) of the pixel centres."""
    H, W = size
    v, u = torch.meshgrid(torch.arange(H, dtype=torch.float64), torch.arange(W, dtype=torch.float64), indexing="ij")
    return torch.stack([u, v])


def optical_flow(depth: torch.Tensor, K: torch.Tensor, T_1_2: torch.Tensor) -> torch.Tensor:
    """Exact optical flow from frame 1 to frame 2 of a static scene.

    Pixel `u1` of frame 1 is back-projected with its depth, moved into frame 2 and projected there at
    `u2`; the flow is `u2 - u1`. A sky pixel (infinite depth) is a point at infinity: its flow is the
    rotation-only flow, independent of the translation. Pixels whose point (or, for sky, direction) lies
    on or behind the image plane of camera 2 have no image position: their flow is NaN (`flow_mask`
    marks them invalid). Points leaving the view or occluded in frame 2 keep their geometric flow.

    Args:
        depth: (H, W) z of each pixel's point in camera 1 (`Render.depth`), > 0, inf for sky.
        K: (3, 3) intrinsics of both frames.
        T_1_2: (4, 4) pose of camera 2 in camera 1, `inv(T_w_1) @ T_w_2`.

    Returns:
        (2, H, W) flow (u, v) in pixels, in the dtype of `depth`.
    """
    positions, _ = _flow_target(depth, K, T_1_2)
    return (positions - _pixel_grid(depth.shape)).to(depth.dtype)


def flow_mask(depth: torch.Tensor, K: torch.Tensor, T_1_2: torch.Tensor,
              depth_2: torch.Tensor | None = None) -> torch.Tensor:
    """Pixels of frame 1 whose `optical_flow` lands on a visible point of frame 2.

    Valid: in front of camera 2 and within the hull of its pixel centres, `[0, W-1] x [0, H-1]` (where
    bilinear sampling of frame 2 needs no padding). With `depth_2`, also not occluded: the point's depth
    in camera 2 is at most `1 + OCCLUSION_TOLERANCE` times the largest depth of the 4 pixels around its
    position (for a plane the depth there lies between theirs, so only a nearer surface fails the test).

    Args:
        depth: (H, W) depth of frame 1, as for `optical_flow`.
        K: (3, 3) intrinsics.
        T_1_2: (4, 4) pose of camera 2 in camera 1.
        depth_2: optional (H, W) depth of frame 2 (`Render.depth`, inf for sky).

    Returns:
        (H, W) bool.
    """
    H, W = depth.shape
    positions, z_2 = _flow_target(depth, K, T_1_2)
    u, v = positions
    valid = (u >= 0) & (u <= W - 1) & (v >= 0) & (v <= H - 1)  # False for NaN
    if depth_2 is None:
        return valid
    u0 = torch.where(valid, u, torch.zeros_like(u)).floor().long()
    v0 = torch.where(valid, v, torch.zeros_like(v)).floor().long()
    u1, v1 = (u0 + 1).clamp(max=W - 1), (v0 + 1).clamp(max=H - 1)
    d = depth_2.to(torch.float64)
    nearest_far = torch.stack([d[v0, u0], d[v0, u1], d[v1, u0], d[v1, u1]]).amax(0)
    return valid & (z_2 <= (1 + OCCLUSION_TOLERANCE) * nearest_far)


# ---------------------------------------------------------------------------------------------- flow pairs

FLOW_PAIRS_PER_SEQUENCE = 20  # candidate pairs drawn from one motion and its scene
FLOW_PAIR_SPACING = 10  # frames between the first frames of consecutive candidate pairs of a sequence
VAL_FRACTION = 0.1  # share of the pairs, the last ones, in the val split


@dataclass
class FlowSetSummary:
    """What `generate_flow` wrote: `pairs` in all, `val` of them in the val split, `skipped` candidate
    pairs left out (points passing behind the camera), flow magnitudes `mean_flow` and `max_flow` (px)."""

    pairs: int
    val: int
    skipped: int
    mean_flow: float
    max_flow: float


def flow_sequence(index: int, size: tuple[int, int], motion: str, seed: int, gap: int,
                  room_objects: int | None = None) -> SyntheticSequence:
    """Sequence `index` of the flow pairs: seed `seed * SEED_STRIDE + index`, long enough for
    `FLOW_PAIRS_PER_SEQUENCE` candidate pairs (frames `j * FLOW_PAIR_SPACING` and `gap` frames later);
    `room_objects`: see `make_sequence`."""
    frames = (FLOW_PAIRS_PER_SEQUENCE - 1) * FLOW_PAIR_SPACING + gap + 1
    return make_sequence(frames, size, motion, seed * SEED_STRIDE + index, room_objects=room_objects)


def flow_pair(sequence: SyntheticSequence, first: int, second: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames `first` and `second` of `sequence`, uint8 (H, W, 3) each, and the exact flow from the first
    to the second, float32 (H, W, 2) (`optical_flow`: NaN where a point passes behind the camera)."""
    K = torch.from_numpy(sequence.intrinsics)
    T_w_1, T_w_2 = (torch.from_numpy(sequence.poses[i]) for i in (first, second))
    render_1 = render(sequence.scene, T_w_1, K, sequence.size)
    image_2 = render(sequence.scene, T_w_2, K, sequence.size).image
    flow = optical_flow(render_1.depth, K, inverse(T_w_1) @ T_w_2)
    return to_uint8(render_1.image), to_uint8(image_2), flow.permute(1, 2, 0).numpy()


def _flow_candidates(size: tuple[int, int], motion: str, seed: int, gap: int,
                     room_objects: int | None) -> Iterator[tuple[SyntheticSequence, int]]:
    """(sequence, first frame) of the candidate pairs, in order, without end."""
    for index in itertools.count():
        sequence = flow_sequence(index, size, motion, seed, gap, room_objects)
        for first in range(0, FLOW_PAIRS_PER_SEQUENCE * FLOW_PAIR_SPACING, FLOW_PAIR_SPACING):
            yield sequence, first


def val_count(pairs: int) -> int:
    """Pairs in the val split: `VAL_FRACTION` of them, at least 1, and none of a single pair."""
    return min(pairs - 1, max(1, round(VAL_FRACTION * pairs)))


def check_out(out: Path, force: bool) -> bool:
    """Refuse an `out` that is a file, or a non-empty folder unless `force`; True if it holds anything.

    A dataset root pointed at by mistake (real KITTI sequences, their poses) is never written into silently.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: --out is a file, not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return False
    if not force:
        raise ConfigError(f"{out}: --out is not empty (--force writes into it, replacing same-named files)")
    return True


def _check_flow_out(out: Path, pairs: int, force: bool) -> None:
    """`check_out`, and refuse pairs on disk that this run would not overwrite."""
    if not check_out(out, force):
        return
    ours = {pair_paths(out, number)[0] for number in range(1, pairs + 1)}
    stale = sorted(set((out / DATA_DIR).glob(f"*{IMAGE_SUFFIXES[0]}")) - ours)
    if stale:
        raise ConfigError(f"{out / DATA_DIR}: {len(stale)} pairs beyond the {pairs} to write (first {stale[0].name})"
                          " would break the split file; remove them or choose another --out")


def generate_flow(out: str | Path, pairs: int, size: tuple[int, int], seed: int, motion: str, gap: int = 1,
                  force: bool = False, room_objects: int | None = None) -> FlowSetSummary:
    """Render `pairs` FlyingChairs-like pairs with their exact flow into `out` (`dvo.data.chairs` layout).

    Candidate pairs are frames (`j * FLOW_PAIR_SPACING`, `+ gap`) of the sequences `flow_sequence(0, ...)`,
    `flow_sequence(1, ...)`, ..., in order; a candidate with a point passing behind the camera (no finite
    flow) is skipped. Pair i is `data/<i:05d>_img1.ppm`, `_img2.ppm`, `_flow.flo`; the last `val_count`
    pairs form the val split of `FlyingChairs_train_val.txt`. `room_objects`: see `make_sequence`.

    Raises:
        ConfigError: `out` is not empty and not `force`, or holds pairs this run would not overwrite; too
            many pairs for the file names; more candidates skipped than `pairs` (the gap is too large).
    """
    out = Path(out)
    if not 0 < pairs < 10**PAIR_DIGITS:
        raise ConfigError(f"--pairs must lie in 1 ... {10**PAIR_DIGITS - 1}, got {pairs}")
    _check_flow_out(out, pairs, force)
    written, skipped, total, largest = 0, 0, 0.0, 0.0
    candidates = _flow_candidates(size, motion, seed, gap, room_objects)
    with _one_thread():
        while written < pairs:
            sequence, first = next(candidates)
            image_1, image_2, flow = flow_pair(sequence, first, first + gap)
            if not np.isfinite(flow).all():
                skipped += 1
                if skipped > pairs:
                    raise ConfigError(f"{skipped} candidate pairs skipped for points passing behind the camera "
                                      f"with --gap {gap}; use a smaller --gap")
                continue
            written += 1
            write_pair(out, written, image_1, image_2, flow)
            magnitude = np.linalg.norm(flow, axis=-1)
            total, largest = total + float(magnitude.mean()), max(largest, float(magnitude.max()))
    val = val_count(pairs)
    write_split(out, [SPLIT_CODES["train"]] * (pairs - val) + [SPLIT_CODES["val"]] * val)
    return FlowSetSummary(pairs, val, skipped, total / pairs, largest)
