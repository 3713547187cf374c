"""A synthetic sequence: a motion, the scene built around it, the intrinsics and a texture-less stretch,
all from one seed (`make_sequence`); its frames render on demand (`SyntheticSequence.frames`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from dvo.errors import ConfigError
from dvo.render.camera import default_intrinsics, render, to_uint8
from dvo.render.motions import (
    car_motion,
    handheld_motion,
    quick_handheld_motion,
    quick_turns_motion,
    varied_handheld_motion,
)
from dvo.render.scenes import Scene, room_scene, street_scene
from dvo.render.streets import road_scene

KITTI_FOCAL_RATIO = 0.577  # fx / W of KITTI's cameras (707 px at 1226 px)
TUM_FOCAL_RATIO = 0.82  # fx / W of TUM's Kinect (525 px at 640 px)
SEED_STRIDE = 1000  # sequence i of seed s uses seed s * SEED_STRIDE + i

MOTIONS = {"car": (car_motion, street_scene, KITTI_FOCAL_RATIO),
           "road": (car_motion, road_scene, KITTI_FOCAL_RATIO),  # the car in a street as KITTI's (`streets`)
           "handheld": (handheld_motion, room_scene, TUM_FOCAL_RATIO),
           "handheld-varied": (varied_handheld_motion, room_scene, TUM_FOCAL_RATIO),  # the pace drawn too
           "handheld-quick": (quick_handheld_motion, room_scene, TUM_FOCAL_RATIO),  # drawn 3x quicker
           "handheld-turns": (quick_turns_motion, room_scene, TUM_FOCAL_RATIO)}  # that, translating as handheld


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
