"""A sequence on disk (frame files, timestamps, poses, intrinsics) and its reader at a target size."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
import torch

from dvo.data.images import read_rgb
from dvo.errors import DataError


@dataclass
class Sequence:
    """What a dataset reader finds for one sequence.

    Args:
        name: sequence id (`"06"`, `"rgbd_dataset_freiburg1_rpy"`).
        dataset: its profile in `dvo.datasets` (`"kitti"`, `"tum"`): the loss's rotation weight, metrics, files.
        frames: the N frame files in order.
        timestamps: (N,) float64 seconds.
        poses: (N, 4, 4) float64 camera-to-world, or None (sequences without ground truth).
        intrinsics: (3, 3) float64 camera matrix at `native_size`.
        native_size: (H, W) of the files (the first frame's size; every frame must have it).
    """

    name: str
    dataset: str
    frames: list[Path]
    timestamps: np.ndarray
    poses: np.ndarray | None
    intrinsics: np.ndarray
    native_size: tuple[int, int]

    def __len__(self) -> int:
        return len(self.frames)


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


def decode_frame(sequence: Sequence, index: int, size: tuple[int, int]) -> np.ndarray:
    """Frame `index` as RGB uint8 (H, W, 3) at `size`; a frame of another native size is an error."""
    path = sequence.frames[index]
    image = read_rgb(path)
    if image.shape[:2] != tuple(sequence.native_size):
        raise DataError(f"{path}: frame {index} of sequence {sequence.name} is {image.shape[1]}x{image.shape[0]}"
                        f" (WxH), the sequence's frames are {sequence.native_size[1]}x{sequence.native_size[0]}")
    return read_rgb(path, size) if tuple(size) != image.shape[:2] else image


class SequenceReader:
    """Frames of one sequence at a fixed size, decoded from the files or read from a frame cache.

    This is what `DataModule.sequences(split)` returns for full-sequence evaluation.

    Attributes:
        name, dataset: as in `Sequence`.
        size: (H, W) of the frames it returns.
        timestamps: (N,) float64 tensor.
        poses: (N, 4, 4) float64 tensor camera-to-world, or None.
        intrinsics: (3, 3) float32 tensor scaled to `size`.
    """

    def __init__(self, sequence: Sequence, size: tuple[int, int] | None = None,
                 cache_file: Path | None = None) -> None:
        """`cache_file`: a `.npy` (N, H, W, 3) uint8 frame cache (`dvo.data.cache`) read memory-mapped instead
        of decoding; opened lazily in each process, so DataLoader workers share the pages."""
        self.sequence = sequence
        self.name, self.dataset = sequence.name, sequence.dataset
        self.size = cast("tuple[int, int]", tuple(size) if size is not None else tuple(sequence.native_size))
        self.cache_file = cache_file
        self._cached: np.ndarray | None = None
        self.timestamps = torch.from_numpy(np.asarray(sequence.timestamps, dtype=np.float64))
        self.poses = None if sequence.poses is None else torch.from_numpy(sequence.poses.astype(np.float64))
        K = scale_intrinsics(sequence.intrinsics, sequence.native_size, self.size)
        self.intrinsics = torch.from_numpy(K.astype(np.float32))

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_cached": None}

    def _cache(self) -> np.ndarray:
        assert self.cache_file is not None  # only called with a cache file
        if self._cached is None:
            try:
                frames = np.load(self.cache_file, mmap_mode="r")
            except (OSError, ValueError) as err:  # a header numpy cannot read, or data shorter than it says
                reason = " ".join(str(err).split())
                raise DataError(f"{self.cache_file}: frame cache cannot be read ({reason}); `dvo data prepare` "
                                "rebuilds it") from err
            expected = (len(self.sequence), *self.size, 3)
            if frames.shape != expected or frames.dtype != np.uint8:
                raise DataError(f"{self.cache_file}: frame cache holds {frames.dtype} {frames.shape}, "
                                f"expected uint8 {expected}")
            self._cached = frames
        return self._cached

    def __len__(self) -> int:
        return len(self.sequence)

    def frame(self, index: int) -> np.ndarray:
        """(H, W, 3) uint8 RGB frame."""
        if self.cache_file is not None:
            return np.asarray(self._cache()[index])
        return decode_frame(self.sequence, index, self.size)

    def frames(self, indices: list[int] | range) -> torch.Tensor:
        """(n, 3, H, W) uint8 frames, e.g. `reader.frames(range(start, start + chunk))`."""
        stack = np.stack([self.frame(i) for i in indices])
        return torch.from_numpy(stack).permute(0, 3, 1, 2).contiguous()
