"""`TumDataModule`: TUM RGB-D on the shared base (`dvo.data.modules.base.VODataModule`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dvo.data import tum
from dvo.data.modules.base import VODataModule
from dvo.data.sequence import Sequence
from dvo.data.tum import TUM_TEST, TUM_TRAIN

TUM_IMAGE_SIZE = [384, 512]  # H, W: 640x480 frames scaled to multiples of 64 for FlowNetS


class TumDataModule(VODataModule):
    """TUM RGB-D (`ROOT/rgbd_dataset_*`), the paper's 10 test sequences and a documented training list.

    Args:
        root: folder holding the `rgbd_dataset_*` folders.
        missing_gt: "drop" (with a warning naming them) or "error" for frames without ground truth.
        **kwargs: `VODataModule`'s (splits, image_size, windows, cache); `image_size` default [384, 512],
            validation defaults to the test list, as for KITTI.
    """

    default_splits = (TUM_TRAIN, TUM_TEST, TUM_TEST)
    default_image_size = TUM_IMAGE_SIZE

    def __init__(self, root: str = "data/tum", missing_gt: str = "drop", **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.root, self.missing_gt = root, missing_gt

    def read_sequence(self, name: str) -> Sequence:
        return tum.read_sequence(Path(self.root) / name, self.missing_gt)
