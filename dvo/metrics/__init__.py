"""Trajectory and flow metrics that equal the official tools (docs/metrics.md).

The trajectory formulas are the numpy functions of `dvo.core` (re-exported here); the torchmetrics
`Metric`s around them are DDP-safe (list states reduced by concatenation, sum states for flow):

* `kitti`: KITTI odometry drift `t_rel` (%) and `r_rel` (deg/100 m), per length and per speed;
* `ate`: absolute trajectory error after alignment (KITTI and TUM);
* `tum`: TUM relative pose error (RPE) over a fixed time delta;
* `motion`: correlations of the per-frame speed and yaw rate with the truth;
* `flow`: optical-flow end-point error (EPE).
"""

from dvo.core.align import AlignMode
from dvo.core.ate import ate_errors
from dvo.core.kitti import Segments, drift, drift_tables, segment_errors, summarise
from dvo.core.stats import rmse
from dvo.core.tum import RpeErrors, rpe_errors
from dvo.metrics.ate import AbsoluteTrajectoryError
from dvo.metrics.flow import FlowEPE, end_point_error
from dvo.metrics.kitti import KittiDrift
from dvo.metrics.motion import MotionCorrelation
from dvo.metrics.tum import RelativePoseError

__all__ = [
    "AbsoluteTrajectoryError",
    "AlignMode",
    "FlowEPE",
    "KittiDrift",
    "MotionCorrelation",
    "RelativePoseError",
    "RpeErrors",
    "Segments",
    "ate_errors",
    "drift",
    "drift_tables",
    "end_point_error",
    "rmse",
    "rpe_errors",
    "segment_errors",
    "summarise",
]
