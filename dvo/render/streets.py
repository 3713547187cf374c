"""The road scene (`--motion road`): a street as KITTI's car sees it, built around the camera's path.

An asphalt road of a drawn width, the camera in its right lane, kerbs, pavements and grass verges (drawn on the
ground by `dvo.render.materials.ground`); along it facades with windows set back by drawn distances and open
stretches without them, trees (a trunk under a dark, finely textured crown), hedges, lamp posts at the kerb and
parked cars. The cross-section (road width, pavement, how built-up the street is) is drawn per sequence, so the
metres a network reads come from the road and the things a street has, not from one fixed distance to the
buildings. Everything is kept clear of the path, so the camera never passes through a box.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from dvo.render.materials import Material, Road
from dvo.render.scenes import CAMERA_HEIGHT, RENDER_RANGE, Scene, _clear_of

HALF_WIDTH = (3.0, 6.5)  # m, centre line to kerb
PAVEMENT = (1.5, 4.0)  # m, kerb to verge
SLOT = (6.0, 12.0)  # m between the places along each side where something may stand
POLE_EVERY = (20.0, 40.0)  # m
CLEARANCE = 1.0  # m kept free around the camera's path
ROAD_SPACING = 3.0  # m between the points of the road's centre line (chords 0.1 m off a 12 m curve at most)


def _heading(poses: np.ndarray, i: int) -> tuple[float, np.ndarray]:
    """Heading (rad about y) of pose i and the unit vector to its right in x-z."""
    heading = math.atan2(poses[i, 0, 2], poses[i, 2, 2])
    return heading, np.array([math.cos(heading), 0.0, -math.sin(heading)])


class _Street:
    """Boxes of one street, appended row by row (center, half size, yaw, colour, material)."""

    def __init__(self, path: np.ndarray) -> None:
        self.path = path
        self.rows: list[tuple] = []

    def add(self, center: np.ndarray, half: np.ndarray, yaw: float, colour: np.ndarray, material: Material,
            standing: bool = True) -> None:
        """A box (standing on the ground unless `standing` is False), unless it would touch the path."""
        center = center.copy()
        if standing:
            center[1] = CAMERA_HEIGHT - half[1]
        if _clear_of(self.path, center, float(np.hypot(half[0], half[2])), CLEARANCE):
            self.rows.append((center, half, yaw, colour, material))


def _roadside(street: _Street, rng: np.random.Generator, base: np.ndarray, right: np.ndarray, heading: float,
              half_width: float, edge: float, built: float, green: float, parked: float) -> None:
    """What stands at one slot of one side: `base` the road's centre there, `right` the unit vector toward this
    side, `half_width` and `edge` the distances from the centre to the kerb and to the verge; `built`, `green`,
    `parked` the probabilities of a facade, a tree and a parked car."""
    if rng.random() < built:
        half = np.array([rng.uniform(3, 8), rng.uniform(2.5, 12), rng.uniform(4, 10)])
        setback = edge + rng.uniform(0.0, 8.0) + half[0]
        colour = rng.uniform(0.45, 0.9) * (1 + rng.uniform(-0.12, 0.12, 3))
        street.add(base + setback * right, half, heading, colour, Material.FACADE)
    if rng.random() < green:
        height = rng.uniform(1.5, 3.0)
        at = base + (edge + rng.uniform(-1.0, 6.0)) * right
        street.add(at, np.array([0.12, height / 2, 0.12]), heading, np.array([0.25, 0.2, 0.15]), Material.PAINTED)
        crown = np.array([rng.uniform(1.0, 2.5), rng.uniform(1.0, 2.2), rng.uniform(1.0, 2.5)])
        top = at.copy()
        top[1] = CAMERA_HEIGHT - height - crown[1]
        colour = np.array([rng.uniform(0.05, 0.15), rng.uniform(0.1, 0.25), rng.uniform(0.03, 0.1)])
        street.add(top, crown, heading + rng.uniform(-0.5, 0.5), colour, Material.FOLIAGE, standing=False)
    elif rng.random() < green / 2:
        hedge = np.array([rng.uniform(0.4, 0.7), rng.uniform(0.4, 1.0), rng.uniform(2.0, 5.0)])
        colour = np.array([rng.uniform(0.05, 0.12), rng.uniform(0.1, 0.2), rng.uniform(0.03, 0.08)])
        street.add(base + (edge + 0.6 + hedge[0]) * right, hedge, heading, colour, Material.FOLIAGE)
    if rng.random() < parked:
        street.add(base + (half_width - 1.0) * right, np.array([0.9, 0.75, 2.2]), heading, rng.uniform(0.1, 0.9, 3),
                   Material.PAINTED)


def road_scene(poses: np.ndarray, rng: np.random.Generator, seed: int) -> Scene:
    """The street of a car path: ground with the road drawn on it, and the roadside things along both sides."""
    path = poses[:, :3, 3]
    half_width, pavement = rng.uniform(*HALF_WIDTH), rng.uniform(*PAVEMENT)
    centre_line = bool(rng.random() < 0.6)
    lane = rng.uniform(0.3, 0.5) * half_width if centre_line else rng.uniform(-0.5, 0.5)
    built, green, parked = rng.uniform(0.2, 0.9), rng.uniform(0.2, 0.9), rng.uniform(0.0, 0.5)
    rights = np.stack([_heading(poses, i)[1] for i in range(len(poses))])
    centre = path - lane * rights  # the camera drives `lane` m right of the centre line
    lo, hi = path.min(0) - RENDER_RANGE, path.max(0) + RENDER_RANGE
    middle = (lo + hi) / 2
    street = _Street(path)
    street.rows.append((np.array([middle[0], CAMERA_HEIGHT + 0.5, middle[2]]),
                        np.array([(hi - lo)[0] / 2, 0.5, (hi - lo)[2] / 2]), 0.0, np.full(3, 0.45), Material.GROUND))
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=-1))])
    edge = half_width + pavement
    s, next_pole = 0.0, rng.uniform(*POLE_EVERY)
    while s <= arc[-1]:
        i = min(int(np.searchsorted(arc, s)), len(path) - 1)
        heading, right = _heading(poses, i)
        for side in (-1.0, 1.0):
            _roadside(street, rng, centre[i], side * right, heading, half_width, edge, built, green, parked)
        if s >= next_pole:
            side = rng.choice([-1.0, 1.0])
            street.add(centre[i] + side * (half_width + 0.4) * right, np.array([0.07, rng.uniform(3.0, 4.0), 0.07]),
                       heading, np.full(3, 0.55), Material.PAINTED)
            next_pole = s + rng.uniform(*POLE_EVERY)
        s += rng.uniform(*SLOT)
    samples = np.arange(0.0, arc[-1] + ROAD_SPACING, ROAD_SPACING)
    centre_xz = np.stack([np.interp(samples, arc, centre[:, k]) for k in (0, 2)], -1)
    road = Road(torch.tensor(centre_xz, dtype=torch.float32), torch.tensor(samples, dtype=torch.float32),
                float(half_width), float(pavement), centre_line)
    centers, halves, yaws, colours, materials = zip(*street.rows, strict=True)

    def rows(values: tuple) -> torch.Tensor:
        return torch.tensor(np.array(values), dtype=torch.float32)

    return Scene(rows(centers), rows(halves), rows(yaws), rows(colours).clamp(0, 1),
                 torch.zeros(len(centers), dtype=torch.bool), 1.0, seed,
                 torch.tensor([int(m) for m in materials], dtype=torch.int64), road)
