"""Trajectory and flow metrics that equal the official tools (docs/metrics.md).

Pure tensor functions and torchmetrics `Metric`s around them, DDP-safe (list states reduced by
concatenation, sum states for flow):

* `kitti`: KITTI odometry drift `t_rel` (%) and `r_rel` (deg/100 m), per length and per speed;
* `ate`: absolute trajectory error after alignment (KITTI and TUM);
* `tum`: TUM relative pose error (RPE) over a fixed time delta;
* `flow`: optical-flow end-point error (EPE).
"""

from dvo.geometry import AlignMode
from dvo.metrics.ate import AbsoluteTrajectoryError, ate_errors, rmse
from dvo.metrics.flow import FlowEPE, end_point_error
from dvo.metrics.kitti import KittiDrift, Segments, drift, drift_tables, segment_errors, summarise
from dvo.metrics.tum import RelativePoseError, RpeErrors, rpe_errors

__all__ = [
    "AbsoluteTrajectoryError",
    "AlignMode",
    "FlowEPE",
    "KittiDrift",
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
