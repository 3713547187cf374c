"""Metric speed on the real trajectories: KITTI drift on 00, TUM association + ATE and RPE on fr2/desk.

In-process medians after a warm-up, files already read, of the numpy core (`dvo.core`) that both
`dvo evaluate` and the training metrics run. Targets (../shared/specs/METRICS.md): the C++ devkit takes
about 0.03 s on KITTI 00; well under 0.1 s for KITTI and 0.2 s for TUM association + ATE. The whole
`dvo evaluate` process is measured against evo in `bench_evaluate`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from benchmarks.common import Result, median_time
from dvo.core.association import associate
from dvo.core.ate import ate_errors
from dvo.core.kitti import segment_errors, summarise
from dvo.core.trajectory import read_kitti, read_tum
from dvo.core.tum import rpe_errors

TRAJECTORIES = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "trajectories"


def run() -> list[Result]:
    if not TRAJECTORIES.is_dir():
        return []
    estimates = TRAJECTORIES / "estimates"
    kitti_gt = read_kitti(TRAJECTORIES / "kitti_gt" / "00.txt").poses
    kitti_est = read_kitti(estimates / "KITTI_00_ORB.txt").poses
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the real fr2/desk ground truth repeats one stamp
        desk_gt = read_tum(estimates / "fr2_desk_groundtruth.txt")
    desk_est = read_tum(estimates / "fr2_desk_ORB.txt")

    def ate() -> None:
        index_gt, index_est = associate(desk_gt.timestamps, desk_est.timestamps)
        ate_errors(desk_est.positions[index_est], desk_gt.positions[index_gt], "se3")

    cases = [
        (
            "KITTI drift, 00 ORB-SLAM2 (4,541 poses)",
            "target well under 0.1 s",
            lambda: summarise(segment_errors(kitti_est, kitti_gt)),
        ),
        ("TUM association + ATE, fr2/desk (20,957 gt stamps)", "target well under 0.2 s", ate),
        (
            "TUM RPE 1 s, fr2/desk ORB-SLAM2",
            "all pairs, no subsampling",
            lambda: rpe_errors(desk_est.timestamps, desk_est.poses, desk_gt.timestamps, desk_gt.poses),
        ),
        (
            "read TUM file, fr2/desk ORB-SLAM2 (2,893 poses)",
            "line checks",
            lambda: read_tum(estimates / "fr2_desk_ORB.txt"),
        ),
        (
            "read TUM file, fr2/desk ground truth (20,957 poses)",
            "line checks, one repeated stamp",
            lambda: _quietly(read_tum, estimates / "fr2_desk_groundtruth.txt"),
        ),
    ]
    return [Result("metrics", name, median_time(fn), "s", f"numpy; {note}") for name, note, fn in cases]


def _quietly(fn, *args):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args)
