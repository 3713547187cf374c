"""Scenes: oriented boxes (yaw about the vertical axis), and the street and the furnished room built around
a camera path.

The ground and a room are boxes too, seen from outside (street) or from inside (room); the buildings,
parked boxes and furniture are kept clear of the path, so the camera never passes through a box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from dvo.geometry import euler_to_rotmat
from dvo.render.materials import Road

CAMERA_HEIGHT = 1.65  # m above the ground, as KITTI's left camera
RENDER_RANGE = 120.0  # m; boxes beyond it are not intersected
INDOOR_SCALE = 0.2  # texture cells are this much smaller in rooms, seen from 1-4 m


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
        materials: (K,) int64 `dvo.render.materials.Material` of each box; None paints every box.
        road: the road a `GROUND` box draws (`dvo.render.materials.Road`), or None.
    """

    centers: torch.Tensor
    half_sizes: torch.Tensor
    yaws: torch.Tensor
    colors: torch.Tensor
    inside: torch.Tensor
    texture_scale: float = 1.0
    seed: int = 0
    materials: torch.Tensor | None = None
    road: Road | None = None

    def rotations(self) -> torch.Tensor:
        """(K, 3, 3) box-to-world rotations."""
        angles = torch.stack([torch.zeros_like(self.yaws), self.yaws, torch.zeros_like(self.yaws)], -1)
        return euler_to_rotmat(angles, "xyz")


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
