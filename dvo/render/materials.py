"""Surface materials of the road scenes (`dvo.render.streets`): the look of a hit by what the box is.

The first scenes paint every box in one way (`PAINTED`: a base colour under value noise and a checker). Real
streets differ in ways a network reads motion and metres from: an asphalt road of a known width between kerbs
with lane marks, pavements and grass verges (`GROUND`, drawn by each point's distance to the road's centre line,
`Road`), facades with rows of windows (`FACADE`), and dark, finely textured foliage (`FOLIAGE`), a third of a
real KITTI frame. Every pattern is box-filtered over the pixel's footprint on the surface (`band`), so lines and
fine texture fade into their mean colour far away instead of aliasing.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import torch

from dvo.render.textures import _value_noise


class Material(IntEnum):
    """What a box is made of (`Scene.materials`)."""

    PAINTED = 0  # base colour x value noise and checker (`dvo.render.textures.texture`)
    GROUND = 1  # road, lane marks, kerbs, pavement and verge by the distance to the road (`Road`)
    FACADE = 2  # the painted wall with a grid of dark windows
    FOLIAGE = 3  # dark leaves: fine, strong texture


ASPHALT = (0.27, 0.27, 0.28)
LANE_PAINT = (0.85, 0.85, 0.82)
KERB = (0.62, 0.61, 0.58)
PAVEMENT = (0.52, 0.5, 0.47)
GRASS = (0.2, 0.28, 0.1)
WINDOW = (0.1, 0.12, 0.16)
KERB_WIDTH = 0.25  # m
LINE_HALF_WIDTH = 0.06  # m, the painted lines
DASH, DASH_PERIOD = 3.0, 9.0  # m, the centre line's dashes along the road
WINDOW_PERIOD = (3.0, 3.2)  # m between windows along a facade and between storeys
WINDOW_HALF = (0.65, 0.75)  # m, a window's half width and half height
GROUND_OCTAVES = ((3.0, 0.3), (0.8, 0.35), (0.2, 0.35), (0.06, 0.3))  # (cell m, amplitude): patches to grain
FACADE_OCTAVES = ((2.0, 0.3), (0.4, 0.3), (0.1, 0.2))
FOLIAGE_OCTAVES = ((0.8, 0.5), (0.25, 0.6), (0.08, 0.6))


@dataclass
class Road:
    """The road a street is built along: its centre line and cross-section.

    Attributes:
        points: (M, 2) float32 x, z of the centre line (m), a few metres apart at most.
        arc: (M,) float32 arc length of each point (m).
        half_width: m from the centre line to each kerb.
        pavement: m of pavement beyond each kerb; the verge lies beyond it.
        centre_line: a dashed centre line (two lanes).
    """

    points: torch.Tensor
    arc: torch.Tensor
    half_width: float
    pavement: float
    centre_line: bool


def band(x: torch.Tensor, low: float, high: float, footprint: torch.Tensor) -> torch.Tensor:
    """Share of the pixel footprint [x - f/2, x + f/2] that lies in [low, high]: (P,) in [0, 1]."""
    half = footprint / 2
    return ((torch.minimum(x + half, torch.full_like(x, high)) - torch.maximum(x - half, torch.full_like(x, low)))
            / footprint).clamp(0, 1)


def fine_noise(uv: torch.Tensor, footprint: torch.Tensor, salt: torch.Tensor,
               octaves: tuple[tuple[float, float], ...]) -> torch.Tensor:
    """Value-noise octaves around 0 (each fading out below twice the footprint): (P,) about [-1, 1]."""
    value = torch.zeros_like(footprint)
    for cell, amplitude in octaves:
        weight = (cell / (2 * footprint) - 1).clamp(0, 1)
        value = value + weight * amplitude * 2 * (_value_noise(uv, cell, salt) - 0.5)
    return value


def _mix(base: torch.Tensor, colour: tuple[float, float, float], share: torch.Tensor) -> torch.Tensor:
    """(P, 3) colours moved toward `colour` by (P,) `share`."""
    return base + (torch.tensor(colour) - base) * share[:, None]


def road_position(xz: torch.Tensor, road: Road) -> tuple[torch.Tensor, torch.Tensor]:
    """Distance from the centre line (m, unsigned: a band around it is `band(d, -w, w, f)`) and arc length
    along it of (P, 2) ground points.

    Only the segments near the points' bounding box are searched: a point farther than the road's
    cross-section from all of them lies on the verge whichever segment is nearest (its arc length is then
    that of the nearest searched segment, or 0).
    """
    margin = road.half_width + road.pavement + 1.0
    lo, hi = xz.min(0).values - margin, xz.max(0).values + margin
    a_all, b_all = road.points[:-1], road.points[1:]
    near = ((torch.minimum(a_all, b_all) <= hi) & (torch.maximum(a_all, b_all) >= lo)).all(-1)
    index = torch.nonzero(near).squeeze(-1)
    if not len(index):
        return torch.full_like(xz[:, 0], 1e9), torch.zeros_like(xz[:, 0])
    (ax, az), (bx, bz) = a_all[index].T, b_all[index].T
    abx, abz = bx - ax, bz - az  # (M',) the segments, component by component: no (P, M', 2) reductions
    rx, rz = xz[:, :1] - ax, xz[:, 1:] - az  # (P, M')
    s = ((rx * abx + rz * abz) / (abx * abx + abz * abz).clamp_min(1e-9)).clamp(0, 1)
    gx, gz = rx - s * abx, rz - s * abz
    squared, nearest = (gx * gx + gz * gz).min(dim=1)
    length = (abx * abx + abz * abz).sqrt()[nearest]
    arc = road.arc[index][nearest] + s.gather(1, nearest[:, None])[:, 0] * length
    return squared.sqrt(), arc


def ground(xz: torch.Tensor, footprint: torch.Tensor, road: Road, salt: torch.Tensor) -> torch.Tensor:
    """(P, 3) albedo of ground points (P, 2) x, z: asphalt with lane marks, kerbs, pavement, grass verge."""
    distance, arc = road_position(xz, road)
    grain = fine_noise(xz, footprint, salt, GROUND_OCTAVES)
    colour = _mix(torch.tensor(GRASS).expand(len(xz), 3).clone(), PAVEMENT,
                  band(distance, road.half_width + KERB_WIDTH, road.half_width + road.pavement, footprint))
    colour = _mix(colour, KERB, band(distance, road.half_width, road.half_width + KERB_WIDTH, footprint))
    colour = _mix(colour, ASPHALT, band(distance, -road.half_width, road.half_width, footprint))
    edge = road.half_width - 0.3
    lines = band(distance, edge - LINE_HALF_WIDTH, edge + LINE_HALF_WIDTH, footprint)
    if road.centre_line:
        dashed = band(torch.remainder(arc, DASH_PERIOD), 0.0, DASH, footprint.clamp_max(DASH))
        lines = torch.maximum(lines, band(distance, -LINE_HALF_WIDTH, LINE_HALF_WIDTH, footprint) * dashed)
    colour = _mix(colour, LANE_PAINT, lines)
    grassy = band(distance, road.half_width + road.pavement, 1e9, footprint)
    return colour * (1 + (0.35 + 0.4 * grassy[:, None]) * grain[:, None])


def facade(base: torch.Tensor, uv: torch.Tensor, footprint: torch.Tensor, salt: torch.Tensor) -> torch.Tensor:
    """(P, 3) walls of colour `base`, a little weathered, with a grid of windows over the (P, 2) in-face
    coordinates (m)."""
    base = base * (1 + 0.5 * fine_noise(uv, footprint, salt, FACADE_OCTAVES))[:, None]
    shares = []
    for axis in (0, 1):
        period, half = WINDOW_PERIOD[axis], WINDOW_HALF[axis]
        offset = torch.remainder(uv[:, axis], period) - period / 2
        shares.append(band(offset, -half, half, footprint.clamp_max(period / 2)))
    return _mix(base, WINDOW, shares[0] * shares[1])


def foliage(base: torch.Tensor, uv: torch.Tensor, footprint: torch.Tensor, salt: torch.Tensor) -> torch.Tensor:
    """(P, 3) dark leaves: the base colour under strong fine texture."""
    return base * (1 + fine_noise(uv, footprint, salt, FOLIAGE_OCTAVES)[:, None]).clamp_min(0.05)
