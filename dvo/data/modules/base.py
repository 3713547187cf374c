"""The shared base of the VO DataModules (`VODataModule`: splits, windows, frame cache, frame rate), one DataModule a
module beside it: `kitti`, `tum`, `synthetic`, `mixed`, `chairs`, `synthetic_flow`.

Every constructor argument is a plain value (str, int, float, list, dict), so `dvo fit --config` YAML
(LightningCLI / jsonargparse) configures them; `batch_size` (>= 1) and `num_workers` (>= 0) are typed so
that the parser refuses other values before anything is read, rendered or written. Batches follow docs/architecture.md:

* `train_dataloader()`: windows of `seq_len` frames (`dvo.data.windows.WindowDataset`), shuffled;
* `val_dataloader()`, `test_dataloader()`, `predict_dataloader()`: one **whole sequence** per batch
  (batch size 1): `images` uint8 (1, N, 3, H, W), `poses` float32 (1, N, 4, 4) relative to the first
  frame, `rel_poses` (1, N-1, 4, 4), `intrinsics` (1, 3, 3), `timestamps` float64 (1, N), `frame_index`
  (1, N), `sequence`, `dataset` (lists of one); `poses` and `rel_poses` are absent for sequences
  without ground truth (KITTI 11-21);
* `sequences(split)`: the `dvo.data.sequence.SequenceReader` of each sequence of a split, for
  evaluation loops that read long sequences in chunks: `len(reader)`, `reader.frames(range(a, b))` ->
  uint8 (n, 3, H, W), `reader.poses` (N, 4, 4) float64 camera-to-world or None, `reader.timestamps`
  (N,) float64, `reader.intrinsics` (3, 3) at the frame size, `reader.name`, `reader.dataset`.

Frames are resized to `image_size` and served from the memory-mapped frame cache in `cache_dir`
(built by `prepare_data()` or `dvo data prepare`, rebuilt when frames or size change); `cache_dir: null`
decodes the PNGs every time.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, cast

import lightning as L
import torch
from jsonargparse.typing import NonNegativeInt, PositiveInt
from torch.utils.data import DataLoader, Dataset

from dvo.data.cache import DEFAULT_CACHE_DIR, FrameCache
from dvo.data.resumable import EpochSampler, ResumableDataLoader
from dvo.data.sequence import Sequence, SequenceReader
from dvo.data.windows import WindowDataset
from dvo.errors import ConfigError, DataError
from dvo.geometry import inverse, relative_poses
from dvo.names import check_name

SPLITS = ("train", "val", "test")


class SequenceDataset(Dataset):
    """One whole sequence per item (the val/test/predict batches described in the module docstring)."""

    def __init__(self, readers: list[SequenceReader]) -> None:
        self.readers = readers

    def __len__(self) -> int:
        return len(self.readers)

    def __getitem__(self, index: int) -> dict[str, Any]:
        reader = self.readers[index]
        item = {
            "images": reader.frames(range(len(reader))),
            "intrinsics": reader.intrinsics.clone(),
            "timestamps": reader.timestamps.clone(),
            "frame_index": torch.arange(len(reader)),
            "sequence": reader.name,
            "dataset": reader.dataset,
        }
        if reader.poses is not None:
            item["poses"] = (inverse(reader.poses[0]) @ reader.poses).float()
            item["rel_poses"] = relative_poses(reader.poses).float()
        return item


def run_seed() -> int:
    """The seed `seed_everything` gave torch, which orders the training windows of every epoch."""
    return torch.initial_seed() % 2**31


def sequence_loader(readers: list[SequenceReader], num_workers: int) -> DataLoader:
    """Whole sequences, one a batch, in order; under DDP each rank takes every world_size-th sequence."""
    dataset = SequenceDataset(readers)
    return DataLoader(dataset, batch_size=1, sampler=EpochSampler(len(dataset), shuffle=False), num_workers=num_workers)


class SequenceDataModule(L.LightningDataModule):
    """The contract of every VO DataModule (`VODataModule`, `MixedDataModule`): `seq_len` (training window,
    also the evaluation window by default), `sequences(split)` and `train_dataloader()` from the subclass;
    whole-sequence `val_dataloader`, `test_dataloader` and `predict_dataloader` (the test split) from here."""

    seq_len: int
    num_workers: int

    def sequences(self, split: str) -> list[SequenceReader]:
        """The readers of every sequence of `split` ("train", "val" or "test")."""
        raise NotImplementedError

    def _sequence_loader(self, split: str) -> DataLoader:
        return sequence_loader(self.sequences(split), self.num_workers)

    def val_dataloader(self) -> DataLoader:
        return self._sequence_loader("val")

    def test_dataloader(self) -> DataLoader:
        return self._sequence_loader("test")

    def predict_dataloader(self) -> DataLoader:
        return self._sequence_loader("test")


def every(sequence: Sequence, step: int, phase: int = 0) -> Sequence:
    """The sequence at every `step`-th frame from frame `phase` < `step` (frames, timestamps, poses), itself when
    `step` is 1."""
    if step == 1:
        return sequence
    if len(sequence) - phase < 2 * step:
        raise DataError(f"sequence {sequence.name}: {len(sequence)} frames are too few for frame_step {step}"
                        + (f" from frame {phase}" if phase else ""))
    frames = slice(phase, None, step)
    poses = None if sequence.poses is None else sequence.poses[frames]
    return dataclasses.replace(sequence, frames=sequence.frames[frames], timestamps=sequence.timestamps[frames],
                               poses=poses)


class VODataModule(SequenceDataModule):
    """Shared machinery of the VO DataModules, and the signature each dataset's extends (its own options first,
    these through `**kwargs`); subclasses say how to read one sequence and give their defaults.

    Args:
        train_sequences, val_sequences, test_sequences: sequence names of each split (default the dataset's
            `default_splits`).
        image_size: [H, W] of the frames served (default the dataset's `default_image_size`); empty list keeps
            each sequence's native size.
        seq_len: T, frames per training window.
        stride: frames between the starts of consecutive training windows.
        skips: frame steps inside a window (speed augmentation); each enumerates its windows.
        batch_size: training windows per batch.
        num_workers: DataLoader worker processes.
        cache_dir: folder of the frame cache; None decodes every frame every time.
        frame_step: every sequence of every split is read at every `frame_step`-th frame (a lower frame
            rate: 30 Hz TUM footage at 3 is 10 Hz, three times the image motion between frames). The
            timestamps and poses follow, so RPE per second and drift stay comparable.
        train_phases: research switch (docs/model.md, "Research switches"): with `frame_step` k > 1, the training
            windows come from all k phases of each training sequence (frames p, p + k, p + 2k, ... for p < k),
            each read as its own sequence: k times the windows of the same footage at the same frame rate, where
            by default the frames between are never seen. Validation and test read phase 0 as always.
    """

    default_splits: ClassVar[tuple[list[str], list[str], list[str]]] = ([], [], [])  # train, val, test
    default_image_size: ClassVar[list[int]] = []

    def __init__(self, train_sequences: list[str] | None = None, val_sequences: list[str] | None = None,
                 test_sequences: list[str] | None = None, image_size: list[int] | None = None, seq_len: int = 11,
                 stride: int = 1, skips: list[int] | None = None, batch_size: PositiveInt = 4,
                 num_workers: NonNegativeInt = 0, cache_dir: str | None = DEFAULT_CACHE_DIR,
                 frame_step: PositiveInt = 1, train_phases: bool = False) -> None:
        super().__init__()
        size = self.default_image_size if image_size is None else image_size
        if size and (len(size) != 2 or min(size) < 1):
            raise ConfigError(f"image_size must be [H, W] with positive sizes, got {size}")
        given = (train_sequences, val_sequences, test_sequences)
        self.splits = {split: [check_name(name) for name in (default if names is None else names)]
                       for split, names, default in zip(SPLITS, given, self.default_splits, strict=True)}
        self.image_size = (size[0], size[1]) if size else None
        self.seq_len, self.stride, self.skips = seq_len, stride, list(skips or [1])
        self.batch_size, self.num_workers, self.frame_step = batch_size, num_workers, frame_step
        self.train_phases = train_phases
        self.cache = FrameCache(cache_dir) if cache_dir is not None else None
        self._readers: dict[str, list[SequenceReader]] = {}

    def read_sequence(self, name: str) -> Sequence:
        """The sequence `name` on disk (frames listed, not decoded)."""
        raise NotImplementedError

    def _reader(self, sequence: Sequence) -> SequenceReader:
        size = self.image_size or cast("tuple[int, int]", tuple(sequence.native_size))
        return self.cache.reader(sequence, size) if self.cache is not None else SequenceReader(sequence, size)

    def sequences(self, split: str) -> list[SequenceReader]:
        """The readers of every sequence of `split` ("train", "val" or "test"); see the module docstring."""
        if split not in SPLITS:
            raise ConfigError(f"unknown split {split!r}, expected one of {SPLITS}")
        if split not in self._readers:
            if not self.splits[split]:
                raise DataError(f"{type(self).__name__}: the {split} split lists no sequences")
            self._readers[split] = [self._reader(every(self.read_sequence(name), self.frame_step))
                                    for name in self.splits[split]]
        return self._readers[split]

    def prepare_data(self) -> None:
        """Check every listed sequence and build its frame cache."""
        for split in SPLITS:
            if self.splits[split]:
                self.sequences(split)

    def train_dataset(self) -> WindowDataset:
        readers = self.sequences("train")
        if self.train_phases and self.frame_step > 1:
            footage = [self.read_sequence(name) for name in self.splits["train"]]  # read once for every phase
            readers = readers + [self._reader(every(sequence, self.frame_step, phase))
                                 for phase in range(1, self.frame_step) for sequence in footage]
        return WindowDataset(readers, self.seq_len, self.stride, self.skips)

    def train_dataloader(self) -> DataLoader:
        dataset = self.train_dataset()
        return ResumableDataLoader(dataset, EpochSampler(len(dataset), seed=run_seed()), batch_size=self.batch_size,
                                   num_workers=self.num_workers, persistent_workers=self.num_workers > 0)
