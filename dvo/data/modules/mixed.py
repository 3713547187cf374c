"""`MixedDataModule`: several VO datasets in one, training windows drawn by per-dataset weights."""

from __future__ import annotations

import torch
from jsonargparse.typing import NonNegativeInt, PositiveInt
from torch.utils.data import ConcatDataset, DataLoader

from dvo.data.cache import DEFAULT_CACHE_DIR
from dvo.data.modules.base import SequenceDataModule, VODataModule
from dvo.data.modules.kitti import KittiDataModule
from dvo.data.modules.synthetic import SyntheticDataModule
from dvo.data.modules.tum import TumDataModule
from dvo.data.resumable import EpochSampler, ResumableDataLoader
from dvo.data.sequence import SequenceReader
from dvo.errors import ConfigError, DataError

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
