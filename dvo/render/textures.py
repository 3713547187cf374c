"""Procedural textures: an integer lattice hash, smooth value noise, the texture of a surface and the sky.

`texture` mixes octaves of value noise and a checker pattern whose octaves fade out below the pixel
footprint, so the frames carry trackable features without aliasing; a box face's salt (seed, box, face)
makes each face look different. The sky's colour depends on the ray's elevation only.
"""

from __future__ import annotations

import torch

SKY_TOP = (0.55, 0.7, 0.95)
SKY_HORIZON = (0.9, 0.92, 0.95)
NOISE_OCTAVES = ((2.0, 0.45), (0.5, 0.35), (0.125, 0.2))  # (cell size in m, amplitude) outdoors
CHECKER_CELL = 1.0  # m, outdoors
CHECKER_AMPLITUDE = 0.25
_HASH_MASK = 0x7FFFFFFF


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
