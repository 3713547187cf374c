"""A user's own footage (`dvo predict-seq --dataset images`): a folder of frames or a video file, no ground truth.

A folder's frames are its image files sorted by name, numbers compared as numbers (`frame2` before `frame10`);
its reader is a `SequenceReader`. A video (anything OpenCV's FFmpeg backend reads: MP4, AVI, MKV, ...) is
decoded in order, chunk by chunk (`VideoReader`): never the whole video in memory. Its frames are counted by
decoding it once at the start (a container's frame count is an estimate). Timestamps are frame index / fps.
Both resample the frames to the network's camera (`camera`) or resize them (`size`), as `SequenceReader` does.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import torch

from dvo.data.camera import Camera, Framing
from dvo.data.images import image_size
from dvo.data.sequence import FrameSource, Sequence, SequenceReader, stack_frames
from dvo.errors import DataError

FOOTAGE = "images"  # `--dataset images`; the `dataset` of footage's readers (no profile: nothing to evaluate)
FOOTAGE_FORMAT = "tum"  # its trajectory files: timestamps from the frame rate
FOOTAGE_PLANE = "xz"  # its top views: the camera's x (right) and z (forward), the ground of a forward camera
DEFAULT_FPS = 10.0  # Hz
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff", ".webp")
MIN_FRAMES = 2  # a trajectory needs one pair


def _natural_key(path: Path) -> list[int | str]:
    """Sort key of a file name with its runs of digits as numbers."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def _enough(where: Path, count: int) -> None:
    if count < MIN_FRAMES:
        raise DataError(f"{where}: {count} frame{'s' * (count != 1)}, a trajectory needs at least {MIN_FRAMES}")


def read_folder(root: Path, K: np.ndarray, fps: float) -> Sequence:
    """The frames of a folder (`IMAGE_SUFFIXES`, any names) as a sequence without ground truth.

    Args:
        root: the folder.
        K: (3, 3) camera matrix at the frames' size.
        fps: frame rate (Hz) of the timestamps.

    Raises:
        DataError: no image files, fewer than 2, or an unreadable first frame (the file named); frames of
            another size than the first fail when read (`dvo.data.sequence.decode_frame`).
    """
    frames = sorted((p for p in root.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")),
                    key=_natural_key)
    if not frames:
        raise DataError(f"{root}: no image files ({', '.join(IMAGE_SUFFIXES)}) in the folder")
    _enough(root, len(frames))
    return Sequence(name=root.name, dataset=FOOTAGE, frames=frames, timestamps=np.arange(len(frames)) / fps,
                    poses=None, intrinsics=K, native_size=image_size(frames[0]))


def _capture(path: Path) -> cv2.VideoCapture:
    capture = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    if not capture.isOpened():
        raise DataError(f"{path}: not a video OpenCV can read")
    return capture


class VideoReader:
    """The frames of a video file, decoded in order chunk by chunk, with `SequenceReader`'s interface.

    Attributes:
        name: the file's stem; dataset: `FOOTAGE`.
        size: (H, W) of the frames it returns.
        timestamps: (N,) float64 tensor, frame index / fps.
        poses: None (footage has no ground truth).
        intrinsics: (3, 3) float32 tensor of the frames returned.
    """

    def __init__(self, path: Path, K: np.ndarray, fps: float, size: tuple[int, int] | None = None,
                 camera: Camera | None = None) -> None:
        """`K` (3, 3) at the video's size; `size` or `camera` as in `SequenceReader`.

        Raises:
            DataError: not a video, no frame decodes, or fewer than 2 frames.
        """
        self.path, self.name, self.dataset, self.poses = path, path.stem, FOOTAGE, None
        count, native = self._probe()
        _enough(path, count)
        self.framing = Framing.of(Camera(K, native), size, camera)
        self.size = self.framing.target.size
        self.intrinsics = torch.from_numpy(self.framing.target.K.astype(np.float32))
        self.timestamps = torch.arange(count, dtype=torch.float64) / fps
        self._capture: cv2.VideoCapture | None = None
        self._next = 0  # index of the frame the open capture decodes next

    def _probe(self) -> tuple[int, tuple[int, int]]:
        """(frames, (H, W) of the first) of the video, decoding it once."""
        capture = _capture(self.path)
        ok, first = capture.read()
        if not ok:
            raise DataError(f"{self.path}: not a video OpenCV can read (no frame decodes)")
        count = 1
        while capture.grab():
            count += 1
        capture.release()
        return count, (first.shape[0], first.shape[1])

    def __len__(self) -> int:
        return len(self.timestamps)

    def frame(self, index: int) -> np.ndarray:
        """(H, W, 3) uint8 RGB frame; reading forward decodes only the frames between, reading back reopens."""
        if self._capture is None or index < self._next:
            self._capture, self._next = _capture(self.path), 0
        while self._next < index and self._capture.grab():
            self._next += 1
        ok, bgr = self._capture.read()
        self._next += 1
        if not ok:
            raise DataError(f"{self.path}: frame {index} of {len(self)} cannot be decoded")
        if bgr.shape[:2] != self.framing.source.size:
            H, W = self.framing.source.size
            raise DataError(f"{self.path}: frame {index} is {bgr.shape[1]}x{bgr.shape[0]} (WxH), the first is {W}x{H}")
        if self._next == len(self):
            self._capture.release()
            self._capture = None
        return self.framing(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))

    def frames(self, indices: list[int] | range) -> torch.Tensor:
        """(n, 3, H, W) uint8 frames, e.g. `reader.frames(range(start, start + chunk))`."""
        return stack_frames([self.frame(i) for i in indices])


def open_footage(root: Path, K: np.ndarray, fps: float, size: tuple[int, int] | None = None,
                 camera: Camera | None = None) -> FrameSource:
    """The reader of a folder of frames or a video file at `root` (`K` (3, 3) at its native size).

    Raises:
        DataError: `root` is missing, or see `read_folder` / `VideoReader`.
    """
    if root.is_dir():
        return SequenceReader(read_folder(root, K, fps), size, camera=camera)
    if root.is_file():
        return VideoReader(root, K, fps, size, camera)
    raise DataError(f"{root}: no such folder of frames or video file")
