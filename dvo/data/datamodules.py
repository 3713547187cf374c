"""The DataModules under the class paths configurations and checkpoints name (`dvo.data.datamodules.KittiDataModule`):
each lives in its own module of `dvo.data.modules`, on the shared base `dvo.data.modules.base.VODataModule`."""

from dvo.data.modules.base import SPLITS, SequenceDataModule, SequenceDataset, VODataModule, every, sequence_loader
from dvo.data.modules.chairs import ChairsDataModule
from dvo.data.modules.kitti import KITTI_IMAGE_SIZE, KittiDataModule
from dvo.data.modules.mixed import SHARED_ARGS, VO_DATAMODULES, MixedDataModule
from dvo.data.modules.synthetic import (
                                        SYNTH_IMAGE_SIZE,
                                        TEST_PREFIX,
                                        SyntheticDataModule,
                                        exclusive,
                                        render_once,
                                        synthetic_names,
)
from dvo.data.modules.synthetic_flow import SyntheticFlowDataModule
from dvo.data.modules.tum import TUM_IMAGE_SIZE, TumDataModule

__all__ = ["KITTI_IMAGE_SIZE", "SHARED_ARGS", "SPLITS", "SYNTH_IMAGE_SIZE", "TEST_PREFIX", "TUM_IMAGE_SIZE",
           "VO_DATAMODULES", "ChairsDataModule", "KittiDataModule", "MixedDataModule", "SequenceDataModule",
           "SequenceDataset", "SyntheticDataModule", "SyntheticFlowDataModule", "TumDataModule", "VODataModule",
           "every", "exclusive", "render_once", "sequence_loader", "synthetic_names"]
