"""Windows of T frames sliding over sequences: the samples of the VO DataModules.

Each window is `(sequence, start, skip)`: frames `start, start + skip, ..., start + (T-1) skip`. Every
skip in `skips` enumerates its own windows (frame skipping as a speed augmentation: skip 2 doubles the
apparent speed), so the dataset is deterministic and each epoch sees every speed. A sequence shorter
than the longest window is an error, never silently left out.
"""

from __future__ import annotations

from collections.abc import Sequence as Seq

import torch

from dvo.data.sequence import SequenceReader
from dvo.errors import DataError
from dvo.geometry import inverse, relative_poses


def window_span(seq_len: int, skip: int) -> int:
    """Number of frames a window of `seq_len` frames spans at `skip`."""
    return (seq_len - 1) * skip + 1


class WindowDataset(torch.utils.data.Dataset):
    """Windows over the sequences of `readers`; items follow docs/architecture.md.

    Item keys: `images` uint8 (T, 3, H, W); `poses` float32 (T, 4, 4) relative to the window's first frame;
    `rel_poses` float32 (T-1, 4, 4) `inv(T_{t-1}) @ T_t`; `intrinsics` float32 (3, 3); `timestamps`
    float64 (T,); `frame_index` int64 (T,); `sequence` str; `dataset` str.

    Args:
        readers: one per sequence; each needs ground-truth poses.
        seq_len: T, frames per window (at least 2).
        stride: frames between the starts of consecutive windows.
        skips: frame steps inside a window; each one enumerates its windows.
    """

    def __init__(self, readers: list[SequenceReader], seq_len: int, stride: int = 1,
                 skips: Seq[int] = (1,)) -> None:
        if seq_len < 2 or stride < 1 or not skips or min(skips) < 1:
            raise DataError(f"windows need seq_len >= 2, stride >= 1 and skips >= 1, got seq_len={seq_len}, "
                            f"stride={stride}, skips={list(skips)}")
        self.readers, self.seq_len = readers, seq_len
        self.windows: list[tuple[int, int, int]] = []
        for r, reader in enumerate(readers):
            if reader.poses is None:
                raise DataError(f"sequence {reader.name} ({reader.dataset}) has no ground-truth poses for training "
                                f"windows")
            longest = window_span(seq_len, max(skips))
            if len(reader) < longest:
                raise DataError(f"sequence {reader.name} ({reader.dataset}) has {len(reader)} frames, shorter than "
                                f"a window of {seq_len} frames at skip {max(skips)} ({longest} frames)")
            for skip in skips:
                last = len(reader) - window_span(seq_len, skip)
                self.windows += [(r, start, skip) for start in range(0, last + 1, stride)]

    def __len__(self) -> int:
        return len(self.windows)

    def __getitem__(self, index: int) -> dict:
        r, start, skip = self.windows[index]
        reader = self.readers[r]
        assert reader.poses is not None  # checked in __init__
        frames = torch.arange(start, start + window_span(self.seq_len, skip), skip)
        T_w_c = reader.poses[frames]
        poses = inverse(T_w_c[0]) @ T_w_c
        return {
            "images": reader.frames(frames.tolist()),
            "poses": poses.float(),
            "rel_poses": relative_poses(T_w_c).float(),
            "intrinsics": reader.intrinsics.clone(),
            "timestamps": reader.timestamps[frames],
            "frame_index": frames,
            "sequence": reader.name,
            "dataset": reader.dataset,
        }
