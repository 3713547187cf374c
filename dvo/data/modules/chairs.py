"""`ChairsDataModule`: FlyingChairs pairs for the encoder's pretraining."""

from __future__ import annotations

import lightning as L
from jsonargparse.typing import NonNegativeInt, PositiveInt
from torch.utils.data import DataLoader

from dvo.data.chairs import ChairsDataset
from dvo.data.modules.base import run_seed
from dvo.data.resumable import EpochSampler, ResumableDataLoader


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
        return ResumableDataLoader(dataset, EpochSampler(len(dataset), seed=run_seed()), batch_size=self.batch_size,
                                   num_workers=self.num_workers, persistent_workers=self.num_workers > 0)

    def val_dataloader(self) -> DataLoader:
        dataset = ChairsDataset(self.root, self.val_split)
        return DataLoader(dataset, batch_size=self.batch_size, sampler=EpochSampler(len(dataset), shuffle=False),
                          num_workers=self.num_workers)
