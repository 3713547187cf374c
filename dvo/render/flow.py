"""Exact optical flow of rendered frames and FlyingChairs-like flow pairs (`dvo synth --flow`).

`optical_flow` turns a frame's depth (`Render.depth`) and the relative pose of two frames into their
exact flow, `flow_mask` marks the pixels landing on a visible point of the second frame, and
`generate_flow` writes pairs of frames of synthetic sequences with their flow (`dvo.data.chairs` layout).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from dvo.data.chairs import DATA_DIR, IMAGE_SUFFIXES, PAIR_DIGITS, SPLIT_CODES, pair_paths, write_pair, write_split
from dvo.errors import ConfigError
from dvo.geometry import inverse
from dvo.render.camera import pixel_rays, render, to_uint8
from dvo.render.jobs import check_out, one_thread
from dvo.render.sequence import SEED_STRIDE, SyntheticSequence, make_sequence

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
    with one_thread():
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
