"""Reading frames from disk: every failure names the file; grey frames become 3 channels."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from dvo.errors import DataError

RGB_CHANNELS = 3


def image_size(path: Path) -> tuple[int, int]:
    """`(H, W)` of the image file at `path` (decodes it)."""
    return read_rgb(path).shape[:2]


def read_rgb(path: Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """Decode an image file as RGB uint8 `(H, W, 3)`, resized to `size = (H, W)` when given.

    Grey images are repeated to 3 channels; 16-bit images are refused (they are depth maps, not frames).
    """
    if not path.is_file():
        raise DataError(f"{path}: image file is missing")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise DataError(f"{path}: image cannot be decoded (unreadable or truncated file)")
    if image.dtype != np.uint8:
        raise DataError(f"{path}: expected an 8-bit image, got {image.dtype}")
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], RGB_CHANNELS, axis=2)
    elif image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2RGB)
    else:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    return image if size is None else resize(image, size)


def resize(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """`image` (H, W, C) at `size = (H, W)` (area averaging, cv2.INTER_AREA); the same array when it has that size."""
    if image.shape[:2] == tuple(size):
        return image
    return cv2.resize(image, (size[1], size[0]), interpolation=cv2.INTER_AREA)


def write_rgb(path: Path, image: np.ndarray) -> None:
    """Write an RGB uint8 `(H, W, 3)` image (PNG or PPM by the suffix), creating the folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise DataError(f"{path}: cannot write image")
