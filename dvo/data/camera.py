"""Pinhole cameras and frames resampled from one camera to another (the network's "canonical camera").

Conventions: K is the (3, 3) camera matrix of an image of size (H, W) with pixel centres at integer
coordinates (u, v), u to the right, v down. A frame of camera K_s becomes a frame of camera K_d by the affine
map of pixels

    u' = fx_d / fx_s (u - cx_s) + cx_d,    v' = fy_d / fy_s (v - cy_s) + cy_d    ([u', v', 1] = K_d K_s^-1 [u, v, 1])

so that a point projected by K_s lands where K_d projects it: the same rays, another focal length and crop.
A network trained on one camera then sees any camera's frames at its own focal length (TartanVO's motivation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import cv2
import numpy as np

from dvo.data.images import resize

BORDER = cv2.BORDER_REPLICATE  # pixels of the target that no source pixel reaches repeat the nearest edge
IDENTITY_TOLERANCE = 1e-6  # px; an affine map closer than this to the identity leaves the frame as it is


def scale_intrinsics(K: np.ndarray, native: tuple[int, int], size: tuple[int, int]) -> np.ndarray:
    """(3, 3) camera matrix of an image resized from `native` (H, W) to `size` (H, W).

    With pixel centres at integer coordinates a resize by s maps u to (u + 0.5) s - 0.5, so the
    principal point moves the same way and the focal length scales by s.
    """
    sy, sx = size[0] / native[0], size[1] / native[1]
    out = K.copy()
    out[0, 0], out[0, 1], out[1, 1] = K[0, 0] * sx, K[0, 1] * sx, K[1, 1] * sy
    out[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
    out[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
    return out


def pinhole(fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """(3, 3) float64 camera matrix of focal lengths `fx`, `fy` and principal point (`cx`, `cy`), in pixels."""
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)  # K is an array: compare `K` and `size` themselves
class Camera:
    """A pinhole camera: `K` (3, 3) float64 for images of `size` (H, W)."""

    K: np.ndarray
    size: tuple[int, int]

    def at(self, size: tuple[int, int]) -> Camera:
        """The same camera for its images resized to `size` (H, W)."""
        size = cast("tuple[int, int]", tuple(size))
        return self if size == self.size else Camera(scale_intrinsics(self.K, self.size, size), size)

    def to_dict(self) -> dict[str, Any]:
        """Plain lists (`K`, `size`), as a weights-only file holds them; `from_dict` reads them back."""
        return {"K": self.K.tolist(), "size": list(self.size)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Camera:
        K = np.asarray(data["K"], dtype=np.float64)
        size = cast("tuple[int, int]", tuple(int(s) for s in data["size"]))
        if K.shape != (3, 3) or len(size) != 2:
            raise ValueError(f"a camera is K (3, 3) and size (H, W), got K {K.shape} and size {size}")
        return cls(K, size)


def affine_between(K_src: np.ndarray, K_dst: np.ndarray) -> np.ndarray:
    """(2, 3) affine map of pixels of camera `K_src` (3, 3) to pixels of `K_dst` (3, 3): the top rows of
    K_dst K_src^-1 (the module docstring's equations)."""
    return (K_dst @ np.linalg.inv(K_src))[:2]


def to_camera(image: np.ndarray, K: np.ndarray, camera: Camera) -> np.ndarray:
    """Resample an image of camera `K` at its native size to `camera` (its K and size).

    Downscaling first resizes by the focal lengths' ratio with area averaging (cv2.INTER_AREA, no aliasing),
    then shifts and crops by the near-identity remainder (bilinear); a frame already of `camera` is returned
    as it is.

    Args:
        image: (H, W, 3) uint8 frame of camera `K` (3, 3).
        camera: the target camera.

    Returns:
        (h, w, 3) uint8 frame, (h, w) = `camera.size`.
    """
    native = cast("tuple[int, int]", image.shape[:2])
    scale = (camera.K[1, 1] / K[1, 1], camera.K[0, 0] / K[0, 0])  # (y, x)
    reduced = cast("tuple[int, int]", tuple(max(1, round(n * min(s, 1.0))) for n, s in zip(native, scale, strict=True)))
    if reduced != native:
        image, K = resize(image, reduced), scale_intrinsics(K, native, reduced)
    affine = affine_between(K, camera.K)
    if image.shape[:2] == camera.size and np.abs(affine - np.eye(2, 3)).max() < IDENTITY_TOLERANCE:
        return image
    height, width = camera.size
    return cv2.warpAffine(image, affine, (width, height), flags=cv2.INTER_LINEAR, borderMode=BORDER)


@dataclass(frozen=True, eq=False)
class Framing:
    """How the frames of a source camera become the frames a reader returns.

    Attributes:
        source: the camera of the frames as decoded (K at their native size).
        target: the camera of the frames returned (its size is theirs).
        warp: resample to `target` (`to_camera`); else plainly resize, `target` being `source` resized.
    """

    source: Camera
    target: Camera
    warp: bool

    @classmethod
    def of(cls, source: Camera, size: tuple[int, int] | None = None, camera: Camera | None = None) -> Framing:
        """To `camera` when given, else resized to `size` (default: native)."""
        if camera is not None:
            return cls(source, camera, warp=True)
        return cls(source, source.at(size or source.size), warp=False)

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 frame of `source` -> (h, w, 3) of `target`."""
        return to_camera(image, self.source.K, self.target) if self.warp else resize(image, self.target.size)
