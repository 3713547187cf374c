"""LightningDataModules: KITTI, TUM, synthetic, FlyingChairs, and a weighted mix of VO datasets.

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
import fcntl
import os
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

import lightning as L
import torch
from jsonargparse.typing import NonNegativeInt, PositiveInt
from torch.utils.data import ConcatDataset, DataLoader, Dataset

from dvo.data import kitti, tum
from dvo.data.cache import DEFAULT_CACHE_DIR, FrameCache
from dvo.data.chairs import ChairsDataset
from dvo.data.kitti import KITTI_TEST, KITTI_TRAIN
from dvo.data.resumable import EpochSampler, ResumableDataLoader
from dvo.data.sequence import Sequence, SequenceReader
from dvo.data.tum import TUM_TEST, TUM_TRAIN
from dvo.data.windows import WindowDataset
from dvo.datasets import profile, synthetic_layout
from dvo.errors import ConfigError, DataError
from dvo.geometry import inverse, relative_poses
from dvo.names import check_name
from dvo.render import generate, generate_flow

SPLITS = ("train", "val", "test")
TUM_IMAGE_SIZE = [384, 512]  # H, W: 640x480 frames scaled to multiples of 64 for FlowNetS
KITTI_IMAGE_SIZE = [384, 1280]  # the paper's
SYNTH_IMAGE_SIZE = [64, 192]
_COMPLETE = ".complete"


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


def _run_seed() -> int:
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
    """Shared machinery of the VO DataModules; subclasses say how to read one sequence.

    Args:
        train_sequences, val_sequences, test_sequences: sequence names of each split.
        image_size: [H, W] of the frames served; empty list keeps each sequence's native size.
        seq_len: T, frames per training window.
        stride: frames between the starts of consecutive training windows.
        skips: frame steps inside a window (speed augmentation); each enumerates its windows.
        batch_size: training windows per batch.
        num_workers: DataLoader worker processes.
        cache_dir: folder of the frame cache; None decodes every frame every time.
        frame_step: every sequence of every split is read at every `frame_step`-th frame (a lower frame
            rate: 30 Hz TUM footage at 3 is 10 Hz, three times the image motion between frames). The
            timestamps and poses follow, so RPE per second and drift stay comparable.
        train_phases: with `frame_step` k > 1, the training windows come from all k phases of each training
            sequence (frames p, p + k, p + 2k, ... for p < k), each read as its own sequence: k times the
            windows of the same footage at the same frame rate, where by default the frames between are never
            seen. Validation and test read phase 0 as always.
    """

    def __init__(self, train_sequences: list[str], val_sequences: list[str], test_sequences: list[str],
                 image_size: list[int], seq_len: int = 11, stride: int = 1, skips: list[int] | None = None,
                 batch_size: PositiveInt = 4, num_workers: NonNegativeInt = 0,
                 cache_dir: str | None = DEFAULT_CACHE_DIR, frame_step: PositiveInt = 1,
                 train_phases: bool = False) -> None:
        super().__init__()
        if image_size and (len(image_size) != 2 or min(image_size) < 1):
            raise ConfigError(f"image_size must be [H, W] with positive sizes, got {image_size}")
        self.splits = {split: [check_name(name) for name in names] for split, names in
                       (("train", train_sequences), ("val", val_sequences), ("test", test_sequences))}
        self.image_size = (image_size[0], image_size[1]) if image_size else None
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
        return ResumableDataLoader(dataset, EpochSampler(len(dataset), seed=_run_seed()), batch_size=self.batch_size,
                                   num_workers=self.num_workers, persistent_workers=self.num_workers > 0)



class KittiDataModule(VODataModule):
    """KITTI odometry (`ROOT/sequences/NN/...`, `ROOT/poses/NN.txt`), paper split by default.

    The paper has no validation split: by default validation runs on the test sequences (what the paper
    reports); pass `val_sequences` for a clean model selection.

    Args:
        root: the KITTI odometry `dataset` folder.
        camera: `image_0`..`image_3` (grey cameras give 3 equal channels).
        image_size: [H, W], paper [384, 1280].
        (the rest: see `VODataModule`)
    """

    def __init__(self, root: str = "data/kitti", train_sequences: list[str] | None = None,
                 val_sequences: list[str] | None = None, test_sequences: list[str] | None = None,
                 camera: str = "image_2", image_size: list[int] | None = None, seq_len: int = 11, stride: int = 1,
                 skips: list[int] | None = None, batch_size: PositiveInt = 4, num_workers: NonNegativeInt = 0,
                 cache_dir: str | None = DEFAULT_CACHE_DIR, frame_step: PositiveInt = 1,
                 train_phases: bool = False) -> None:
        super().__init__(KITTI_TRAIN if train_sequences is None else train_sequences,
                         KITTI_TEST if val_sequences is None else val_sequences,
                         KITTI_TEST if test_sequences is None else test_sequences,
                         KITTI_IMAGE_SIZE if image_size is None else image_size, seq_len, stride, skips,
                         batch_size, num_workers, cache_dir, frame_step, train_phases)
        self.root, self.camera = root, camera

    def read_sequence(self, name: str) -> Sequence:
        return kitti.read_sequence(self.root, name, self.camera)


class TumDataModule(VODataModule):
    """TUM RGB-D (`ROOT/rgbd_dataset_*`), the paper's 10 test sequences and a documented training list.

    Args:
        root: folder holding the `rgbd_dataset_*` folders.
        missing_gt: "drop" (with a warning naming them) or "error" for frames without ground truth.
        image_size: [H, W], default [384, 512].
        (the rest: see `VODataModule`; validation defaults to the test list, as for KITTI)
    """

    def __init__(self, root: str = "data/tum", train_sequences: list[str] | None = None,
                 val_sequences: list[str] | None = None, test_sequences: list[str] | None = None,
                 missing_gt: str = "drop", image_size: list[int] | None = None, seq_len: int = 11, stride: int = 1,
                 skips: list[int] | None = None, batch_size: PositiveInt = 4, num_workers: NonNegativeInt = 0,
                 cache_dir: str | None = DEFAULT_CACHE_DIR, frame_step: PositiveInt = 1,
                 train_phases: bool = False) -> None:
        super().__init__(TUM_TRAIN if train_sequences is None else train_sequences,
                         TUM_TEST if val_sequences is None else val_sequences,
                         TUM_TEST if test_sequences is None else test_sequences,
                         TUM_IMAGE_SIZE if image_size is None else image_size, seq_len, stride, skips,
                         batch_size, num_workers, cache_dir, frame_step, train_phases)
        self.root, self.missing_gt = root, missing_gt

    def read_sequence(self, name: str) -> Sequence:
        return tum.read_sequence(Path(self.root) / name, self.missing_gt)


def render_once(folder: Path, render: Callable[[Path], object], resume: bool = False) -> Path:
    """`render(partial)` into `<folder>.partial` beside `folder`, renamed to `folder` when complete (marked by a
    `.complete` file); nothing happens when `folder` is complete already. Returns `folder`.

    One process renders at a time (the lock file `.<folder name>.lock` beside it): another one, a second
    sweep cell or a DDP rank, waits and then finds the dataset complete. An interrupted render leaves
    `partial`; with `resume` the next `render(partial)` continues it (the renderer keeps what is finished),
    without it starts over.
    """
    if (folder / _COMPLETE).is_file():
        return folder
    with exclusive(folder.with_name(f".{folder.name}.lock")):
        if not (folder / _COMPLETE).is_file():
            partial = folder.with_name(f"{folder.name}.partial")
            if not resume:
                shutil.rmtree(partial, ignore_errors=True)
            render(partial)
            (partial / _COMPLETE).touch()
            shutil.rmtree(folder, ignore_errors=True)
            os.replace(partial, folder)
    return folder


@contextmanager
def exclusive(lock: Path) -> Iterator[None]:
    """Hold an exclusive lock on the file `lock` (created if missing) for the block; others wait for it."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class SyntheticDataModule(VODataModule):
    """The embedded default: synthetic sequences rendered on first use (no download), read with the
    KITTI or TUM reader of their layout.

    The data lives in `root/<layout>-<motion>-<sequences>x<frames>-<H>x<W>-seed<seed>-tl<fraction>` (and
    `-obj<room_objects>` when given, `-every<render_step>` when above 1), so
    other generation settings never reuse stale frames; it is generated into a partial folder renamed
    when complete, and a render interrupted part way resumes from the sequences it finished
    (`render_once`). The last `val_count` sequences form the val split, the others train; the test split is the
    val split, or, with `test_count` > 0, a separate dataset of `test_count` sequences of `test_frames` frames
    rendered from `test_seed` (other streets, other motion, longer sequences), named `test-<name>`.

    Args:
        root: parent folder of the generated datasets.
        layout: "kitti" or "tum" (also the `dataset` name the samples carry).
        motion: a renderer motion (`dvo.render.MOTIONS`): "car", "road" (KITTI-like streets) or "handheld".
        sequences: number of sequences generated.
        frames: frames per sequence.
        image_size: [H, W] rendered (and served).
        seed: generation seed.
        textureless_fraction: share of each sequence rendered without texture.
        val_count: sequences held out for val (and test, when `test_count` is 0).
        test_count: sequences of the separate test set (0: none, test on the val sequences).
        test_frames: frames per test sequence (default `frames`).
        test_seed: generation seed of the test set (default `seed + 1`; must differ from `seed`).
        test_textureless_fraction: that of the test set (default `textureless_fraction`).
        room_objects: furniture boxes of each hand-held room, training and test sets (default 14,
            `dvo.render.scenes.ROOM_OBJECTS`); hand-held motion only.
        render_step: render only every k-th frame of each sequence's `frames` (training and test sets): the
            frames `frame_step: k` reads from the full footage, the same rooms and paths, at 1/k of the
            rendering time; read them with `frame_step: 1` (`train_phases` has no other phases to take).
        (the rest: see `VODataModule`)
    """

    def __init__(self, root: str = "data/synthetic", layout: str = "kitti", motion: str = "car", sequences: int = 4,
                 frames: int = 300, image_size: list[int] | None = None, seed: int = 0,
                 textureless_fraction: float = 0.0, val_count: int = 1, test_count: NonNegativeInt = 0,
                 test_frames: int | None = None, test_seed: int | None = None,
                 test_textureless_fraction: float | None = None, seq_len: int = 11, stride: int = 1,
                 skips: list[int] | None = None, batch_size: PositiveInt = 4, num_workers: NonNegativeInt = 0,
                 cache_dir: str | None = DEFAULT_CACHE_DIR, frame_step: PositiveInt = 1,
                 room_objects: int | None = None, train_phases: bool = False, render_step: PositiveInt = 1) -> None:
        size = list(SYNTH_IMAGE_SIZE if image_size is None else image_size)
        test_seed = seed + 1 if test_seed is None else test_seed
        if test_count and test_seed == seed:
            raise ConfigError(f"test_seed must differ from seed ({seed}): the test set would repeat the training "
                              "streets")
        names = synthetic_names(layout, sequences)
        held = names[len(names) - val_count :] if val_count else []
        test = [f"{TEST_PREFIX}{name}" for name in synthetic_names(layout, test_count)] if test_count else held
        super().__init__(names[: len(names) - val_count], held, test, size, seq_len, stride, skips, batch_size,
                         num_workers, cache_dir, frame_step, train_phases)
        self.layout, self.motion, self.room_objects, self.render_step = layout, motion, room_objects, render_step
        # name prefix -> (sequences, frames, seed, textureless fraction)
        self.datasets = {"": (sequences, frames, seed, textureless_fraction)}
        if test_count:
            test_tl = textureless_fraction if test_textureless_fraction is None else test_textureless_fraction
            self.datasets[TEST_PREFIX] = (test_count, test_frames or frames, test_seed, test_tl)
        objects = "" if room_objects is None else f"-obj{room_objects}"
        every = "" if render_step == 1 else f"-every{render_step}"
        self.folders = {prefix: Path(root) / (f"{layout}-{motion}-{count}x{n}-{size[0]}x{size[1]}-seed{s}-tl{tl:g}"
                                              f"{objects}{every}") for prefix, (count, n, s, tl) in self.datasets.items()}
        self.folder = self.folders[""]

    def generate(self) -> Path:
        """Render the datasets (training and, with `test_count`, test) unless complete; returns the training one."""
        for prefix in self.datasets:
            self._render(prefix)
        return self.folder

    def _render(self, prefix: str) -> Path:
        count, frames, seed, textureless = self.datasets[prefix]
        size = self.image_size
        assert size is not None  # a synthetic dataset always has a size (its folder names it)
        return render_once(self.folders[prefix], lambda out: generate(
            out, self.layout, count, frames, size, seed, self.motion, textureless, room_objects=self.room_objects,
            force=True, resume=True, render_step=self.render_step), resume=True)  # the partial folder is render_once's own

    def read_sequence(self, name: str) -> Sequence:
        prefix = TEST_PREFIX if name.startswith(TEST_PREFIX) else ""
        self._render(prefix)  # only the dataset read: testing on another test set renders no training data
        folder, stored = self.folders[prefix], name[len(prefix):]
        sequence = profile(self.layout).read_sequence(folder, stored, "image_2", "error")
        return dataclasses.replace(sequence, name=name)


TEST_PREFIX = "test-"  # names of the separate synthetic test set's sequences


def synthetic_names(layout: str, count: int) -> list[str]:
    """The names `dvo.render.generate` gives `count` sequences of `layout`."""
    prefix = synthetic_layout(layout).prefix
    return [f"{prefix}{i:02d}" for i in range(count)]


VO_DATAMODULES: dict[str, type[VODataModule]] = {
    "kitti": KittiDataModule, "tum": TumDataModule, "synthetic": SyntheticDataModule}
SHARED_ARGS = ("image_size", "seq_len", "stride", "skips", "batch_size", "num_workers", "cache_dir", "frame_step",
               "train_phases")


class MixedDataModule(SequenceDataModule):
    """Several VO datasets in one: training windows drawn by per-dataset weights, whole-sequence
    validation/test over all of them. Each sample keeps its `dataset` (so the loss picks its k).

    Example (YAML):

        image_size: [192, 640]
        components:
          kitti: {kind: kitti, root: data/kitti}
          tum: {kind: tum, root: data/tum}
        weights: {kitti: 0.7, tum: 0.3}

    Args:
        components: name -> {"kind": "kitti" | "tum" | "synthetic", plus that DataModule's own arguments};
            the shared arguments below are passed to every component (windows must collate together).
        weights: name -> sampling weight (normalised); a component's windows are drawn with probability
            proportional to its weight whatever its size. Default: equal weights.
        epoch_size: training windows per epoch; default the total number of windows.
        seed: seeds the weighted sampler.
        image_size: [H, W] of every component's frames.
        seq_len, stride, skips, batch_size, num_workers, cache_dir, frame_step, train_phases: see `VODataModule`.
    """

    def __init__(self, components: dict[str, dict], image_size: list[int], weights: dict[str, float] | None = None,
                 epoch_size: int | None = None, seed: int = 0, seq_len: int = 11, stride: int = 1,
                 skips: list[int] | None = None, batch_size: PositiveInt = 4,
                 num_workers: NonNegativeInt = 0, cache_dir: str | None = DEFAULT_CACHE_DIR,
                 frame_step: PositiveInt = 1, train_phases: bool = False) -> None:
        super().__init__()
        if not components:
            raise ConfigError("MixedDataModule needs at least one component")
        self.weights = {name: 1.0 for name in components} if weights is None else dict(weights)
        if set(self.weights) != set(components) or min(self.weights.values()) < 0:
            raise ConfigError(f"weights {self.weights} must give a non-negative weight to each component "
                              f"{sorted(components)}")
        shared = {"image_size": image_size, "seq_len": seq_len, "stride": stride,
                  "skips": skips, "batch_size": batch_size, "num_workers": num_workers, "cache_dir": cache_dir,
                  "frame_step": frame_step, "train_phases": train_phases}
        self.components: dict[str, VODataModule] = {}
        for name, spec in components.items():
            spec = dict(spec)
            kind = spec.pop("kind", None)
            if kind not in VO_DATAMODULES:
                raise ConfigError(f"component {name}: kind must be one of {sorted(VO_DATAMODULES)}, got {kind!r}")
            clash = sorted(set(spec) & set(SHARED_ARGS))
            if clash:
                raise ConfigError(f"component {name}: {clash} are shared settings of MixedDataModule")
            self.components[name] = VO_DATAMODULES[kind](**spec, **shared)
        self.epoch_size, self.seed, self.seq_len = epoch_size, seed, seq_len
        self.batch_size, self.num_workers = batch_size, num_workers

    def prepare_data(self) -> None:
        for component in self.components.values():
            component.prepare_data()

    def sequences(self, split: str) -> list[SequenceReader]:
        """Readers of the split over every component that lists sequences for it."""
        readers = [r for c in self.components.values() if c.splits[split] for r in c.sequences(split)]
        if not readers:
            raise DataError(f"MixedDataModule: the {split} split lists no sequences in any component")
        return readers

    def train_dataloader(self) -> DataLoader:
        names = [n for n in self.components if self.weights[n] > 0]
        parts = [self.components[n].train_dataset() for n in names]
        total = sum(self.weights[n] for n in names)
        per_window = torch.cat([torch.full((len(p),), self.weights[n] / total / len(p), dtype=torch.float64)
                                for n, p in zip(names, parts, strict=True)])
        sampler = EpochSampler(len(per_window), weights=per_window.tolist(),
                               num_samples=self.epoch_size or len(per_window), seed=self.seed)
        return ResumableDataLoader(ConcatDataset(parts), sampler, batch_size=self.batch_size,
                                   num_workers=self.num_workers, persistent_workers=self.num_workers > 0)


class ChairsDataModule(L.LightningDataModule):
    """FlyingChairs pairs for encoder pretraining; items: `images` uint8 (2, 3, H, W), `flow` (2, H, W).

    Args:
        root: the `FlyingChairs_release` folder (holding `data/` and `FlyingChairs_train_val.txt`).
        batch_size: pairs per batch.
        num_workers: DataLoader worker processes.
        val_split: the split validated on ("val"; "train" where a list has no validation pairs).
    """

    def __init__(self, root: str = "data/chairs/FlyingChairs_release", batch_size: PositiveInt = 8,
                 num_workers: NonNegativeInt = 0, val_split: str = "val") -> None:
        super().__init__()
        self.root, self.batch_size, self.num_workers, self.val_split = root, batch_size, num_workers, val_split

    def train_dataloader(self) -> DataLoader:
        dataset = ChairsDataset(self.root, "train")
        return ResumableDataLoader(dataset, EpochSampler(len(dataset), seed=_run_seed()), batch_size=self.batch_size,
                                   num_workers=self.num_workers, persistent_workers=self.num_workers > 0)

    def val_dataloader(self) -> DataLoader:
        dataset = ChairsDataset(self.root, self.val_split)
        return DataLoader(dataset, batch_size=self.batch_size, sampler=EpochSampler(len(dataset), shuffle=False),
                          num_workers=self.num_workers)


class SyntheticFlowDataModule(ChairsDataModule):
    """FlyingChairs-like pairs with exact optical flow, rendered on first use (`dvo synth --flow`): the
    paper's FlyingChairs pretraining of the encoder on data the renderer makes.

    The pairs live in `root/flow-<motion>-<pairs>-<H>x<W>-seed<seed>-gap<gap>` (and `-obj<room_objects>` when
    given), rendered into a temporary folder renamed when complete, and are read by the FlyingChairs reader.

    Args:
        root: parent folder of the rendered sets.
        pairs: number of pairs (the last 10 % validate).
        image_size: [H, W] (multiples of 64 for FlowNetS).
        seed: rendering seed (use another than the VO data's, so that no scene is shared).
        motion: a renderer motion (`dvo.render.MOTIONS`): "car", "road" (KITTI-like streets) or "handheld".
        gap: frames between the two images of a pair.
        batch_size, num_workers: see `ChairsDataModule`.
        room_objects: furniture boxes of each hand-held room (default 14, `dvo.render.scenes.ROOM_OBJECTS`);
            hand-held motion only.
    """

    def __init__(self, root: str = "data/synthetic", pairs: int = 1000, image_size: list[int] | None = None,
                 seed: int = 100, motion: str = "car", gap: int = 1, batch_size: PositiveInt = 16,
                 num_workers: NonNegativeInt = 0, room_objects: int | None = None) -> None:
        size = list(SYNTH_IMAGE_SIZE if image_size is None else image_size)
        objects = "" if room_objects is None else f"-obj{room_objects}"
        folder = Path(root) / f"flow-{motion}-{pairs}-{size[0]}x{size[1]}-seed{seed}-gap{gap}{objects}"
        super().__init__(str(folder), batch_size, num_workers)
        self.pairs, self.seed, self.motion, self.gap = pairs, seed, motion, gap
        self.room_objects = room_objects
        self.size = cast("tuple[int, int]", tuple(size))

    def prepare_data(self) -> None:
        """Render the pairs unless they are complete already."""
        render_once(Path(self.root), lambda out: generate_flow(out, self.pairs, self.size, self.seed, self.motion,
                                                               self.gap, room_objects=self.room_objects))
