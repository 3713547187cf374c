"""`KittiDataModule`: KITTI odometry on the shared base (`dvo.data.modules.base.VODataModule`)."""

from __future__ import annotations

from typing import Any

from dvo.data import kitti
from dvo.data.kitti import KITTI_TEST, KITTI_TRAIN
from dvo.data.modules.base import VODataModule
from dvo.data.sequence import Sequence

KITTI_IMAGE_SIZE = [384, 1280]  # H, W: the paper's


class KittiDataModule(VODataModule):
    """KITTI odometry (`ROOT/sequences/NN/...`, `ROOT/poses/NN.txt`), paper split by default.

    The paper has no validation split: by default validation runs on the test sequences (what the paper
    reports); pass `val_sequences` for a clean model selection.

    Args:
        root: the KITTI odometry `dataset` folder.
        camera: `image_0`..`image_3` (grey cameras give 3 equal channels).
        **kwargs: `VODataModule`'s (splits, image_size, windows, cache); `image_size` default [384, 1280].
    """

    default_splits = (KITTI_TRAIN, KITTI_TEST, KITTI_TEST)
    default_image_size = KITTI_IMAGE_SIZE

    def __init__(self, root: str = "data/kitti", camera: str = "image_2", **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.root, self.camera = root, camera

    def read_sequence(self, name: str) -> Sequence:
        return kitti.read_sequence(self.root, name, self.camera)
