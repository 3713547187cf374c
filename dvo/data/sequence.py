"""A sequence on disk (frame files, timestamps, poses, intrinsics) and its reader at a target size or camera."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, cast

import numpy as np
import torch

from dvo.data.camera import Camera, Framing
from dvo.data.images import read_rgb, resize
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


def decode_frame(sequence: Sequence, index: int, size: tuple[int, int]) -> np.ndarray:
    """Frame `index` as RGB uint8 (H, W, 3) at `size`; a frame of another native size is an error."""
    path = sequence.frames[index]
    image = read_rgb(path)
    if image.shape[:2] != tuple(sequence.native_size):
        raise DataError(f"{path}: frame {index} of sequence {sequence.name} is {image.shape[1]}x{image.shape[0]}"
                        f" (WxH), the sequence's frames are {sequence.native_size[1]}x{sequence.native_size[0]}")
    return resize(image, size)


def stack_frames(images: list[np.ndarray]) -> torch.Tensor:
    """n frames (H, W, 3) uint8 -> (n, 3, H, W) uint8 tensor."""
    return torch.from_numpy(np.stack(images)).permute(0, 3, 1, 2).contiguous()


class FrameSource(Protocol):
    """What streaming a sequence through a network needs (`dvo.inference.predict_reader`): `SequenceReader`,
    or `dvo.data.footage.VideoReader` for a video.

    Attributes:
        name, dataset: as in `Sequence`.
        timestamps: (N,) float64 tensor.
        intrinsics: (3, 3) float32 tensor of the frames returned.
    """

    name: str
    dataset: str
    timestamps: torch.Tensor
    intrinsics: torch.Tensor

    def __len__(self) -> int: ...

    def frames(self, indices: list[int] | range) -> torch.Tensor:
        """(n, 3, H, W) uint8 frames."""
        ...


class SequenceReader:
    """Frames of one sequence at a fixed size, decoded from the files or read from a frame cache.

    This is what `DataModule.sequences(split)` returns for full-sequence evaluation.

    Attributes:
        name, dataset: as in `Sequence`.
        size: (H, W) of the frames it returns.
        timestamps: (N,) float64 tensor.
        poses: (N, 4, 4) float64 tensor camera-to-world, or None.
        intrinsics: (3, 3) float32 tensor of the frames it returns (scaled to `size`, or the `camera`'s).
    """

    def __init__(self, sequence: Sequence, size: tuple[int, int] | None = None,
                 cache_file: Path | None = None, camera: Camera | None = None) -> None:
        """`cache_file`: a `.npy` (N, H, W, 3) uint8 frame cache (`dvo.data.cache`) read memory-mapped instead
        of decoding; opened lazily in each process, so DataLoader workers share the pages. `camera`: resample
        the frames to this camera and its size (`dvo.data.camera.to_camera`, the network's canonical camera)
        instead of resizing them to `size`; not with a cache, which holds resized frames."""
        if camera is not None and (size is not None or cache_file is not None):
            raise ValueError("a SequenceReader resamples to a camera or resizes to a size (or a cache), not both")
        self.sequence = sequence
        self.name, self.dataset = sequence.name, sequence.dataset
        native = cast("tuple[int, int]", tuple(sequence.native_size))
        self.framing = Framing.of(Camera(sequence.intrinsics, native), size, camera)
        self.size = self.framing.target.size
        self.cache_file = cache_file
        self._cached: np.ndarray | None = None
        self.timestamps = torch.from_numpy(np.asarray(sequence.timestamps, dtype=np.float64))
        self.poses = None if sequence.poses is None else torch.from_numpy(sequence.poses.astype(np.float64))
        self.intrinsics = torch.from_numpy(self.framing.target.K.astype(np.float32))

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
        return self.framing(decode_frame(self.sequence, index, self.sequence.native_size))

    def frames(self, indices: list[int] | range) -> torch.Tensor:
        """(n, 3, H, W) uint8 frames, e.g. `reader.frames(range(start, start + chunk))`."""
        return stack_frames([self.frame(i) for i in indices])
