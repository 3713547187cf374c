"""Sampling that resumes exactly where an interrupted run stopped, on one process or under DDP.

Lightning saves the `state_dict()` of a training dataloader in its checkpoints and calls
`load_state_dict()` on resume. `ResumableDataLoader` records how many batches the training loop has
consumed in the current epoch; `EpochSampler` draws its order from `(seed, epoch)` alone and, on resume,
skips the indices of the batches already consumed. Training `2n` steps, or `n` steps and then `n` more
after a restart, therefore sees the same batches in the same order.

Under DDP each rank takes every `world_size`-th index of the epoch's order (the trainer's own
distributed sampler is switched off: `use_distributed_sampler=False`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, Dataset, Sampler


def _rank_world() -> tuple[int, int]:
    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


class EpochSampler(Sampler[int]):
    """Indices of one epoch, determined by `(seed, epoch)`.

    Args:
        size: number of items in the dataset.
        shuffle: a random permutation per epoch (else 0..size-1).
        weights: per-item sampling weights; when given, `num_samples` items are drawn with replacement
            (multi-dataset mixing).
        num_samples: items per epoch when sampling by weight (default `size`).
        seed: base seed of the per-epoch orders.
    """

    def __init__(
        self,
        size: int,
        shuffle: bool = True,
        weights: Sequence[float] | None = None,
        num_samples: int | None = None,
        seed: int = 0,
    ) -> None:
        self.size = size
        self.shuffle = shuffle
        self.weights = None if weights is None else torch.as_tensor(weights, dtype=torch.double)
        self.num_samples = num_samples or size
        self.seed = seed
        self.epoch = 0
        self._skip = 0  # indices of this epoch already consumed before a restart

    def set_epoch(self, epoch: int) -> None:
        if epoch != self.epoch:
            self._skip = 0
        self.epoch = epoch

    def resume(self, epoch: int, consumed: int) -> None:
        """Continue epoch `epoch` after `consumed` indices (of this rank) were used."""
        self.epoch, self._skip = epoch, consumed

    def _order(self) -> torch.Tensor:
        g = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        if self.weights is not None:
            return torch.multinomial(self.weights, self.num_samples, replacement=True, generator=g)
        if self.shuffle:
            return torch.randperm(self.size, generator=g)
        return torch.arange(self.size)

    def __iter__(self) -> Iterator[int]:
        rank, world = _rank_world()
        order = self._order()[rank::world].tolist()
        skip, self._skip = self._skip, 0
        return iter(order[skip:])

    def __len__(self) -> int:
        rank, world = _rank_world()
        total = self.num_samples if self.weights is not None else self.size
        return len(range(rank, total, world))


class ResumableDataLoader(DataLoader):
    """A DataLoader over an `EpochSampler` whose position within the epoch is saved in checkpoints."""

    sampler: EpochSampler

    def __init__(self, dataset: Dataset, sampler: EpochSampler, **kwargs: Any) -> None:
        super().__init__(dataset, sampler=sampler, **kwargs)
        self._consumed = 0

    def __iter__(self) -> Iterator[Any]:  # type: ignore[override]  # yields the batches, not a worker iterator
        self._consumed = 0 if self.sampler._skip == 0 else self._consumed
        for batch in super().__iter__():
            self._consumed += 1
            yield batch
        self._consumed = 0

    def state_dict(self) -> dict[str, int]:
        return {"epoch": self.sampler.epoch, "consumed_batches": self._consumed}

    def load_state_dict(self, state: dict[str, int]) -> None:
        self._consumed = state["consumed_batches"]
        self.sampler.resume(state["epoch"], state["consumed_batches"] * (self.batch_size or 1))
