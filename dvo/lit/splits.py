"""The splits a Lightning subcommand reads: `dvo test` of a checkpoint needs only the test split, whatever else
its data options list (the training split serves the target statistics, which a trained checkpoint holds).

`keep_needed` empties the other splits of the DataModule (and of a `MixedDataModule`'s components) before
Lightning's `prepare_data` checks every listed sequence on disk and builds its cache, so a test of a shipped
checkpoint runs where only the test sequences are.
"""

from __future__ import annotations

from typing import Any

SPLITS_READ = {"validate": ("val",), "test": ("test",), "predict": ("test",)}  # `fit` reads every split
STATISTICS_SPLIT = "train"  # what an untrained network's target statistics are fitted on (VOModule.setup)


def needed(subcommand: str, from_checkpoint: bool) -> tuple[str, ...] | None:
    """The splits `dvo <subcommand>` reads, None for all of them; the training split too without a checkpoint."""
    splits = SPLITS_READ.get(subcommand)
    if splits is None or from_checkpoint:
        return splits
    return (*splits, STATISTICS_SPLIT)


def keep_needed(datamodule: Any, subcommand: str, from_checkpoint: bool) -> None:
    """Empty the splits of `datamodule` (its `splits`, a mapping of split to sequence names) that `dvo
    <subcommand>` does not read; a DataModule without `splits` (FlyingChairs) is left as it is."""
    keep = needed(subcommand, from_checkpoint)
    if keep is None:
        return
    for module in (datamodule, *getattr(datamodule, "components", {}).values()):
        splits = getattr(module, "splits", None)
        if isinstance(splits, dict):
            splits.update({split: [] for split in splits if split not in keep})
