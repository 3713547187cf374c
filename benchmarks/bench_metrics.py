"""Metric speed on the real trajectories: KITTI drift on 00, TUM association + ATE and RPE on fr2/desk.

In-process medians after a warm-up, files already read, with one intra-op thread: the tensors are
small (thousands of 4x4 matrices), and on a shared machine whose cores are busy OpenMP threads mostly
wait for each other (on the 2 shared cores here: 5 ms with one thread, over 300 ms with two). The time
with the default thread count is kept in `extra`. Targets (../shared/specs/METRICS.md): the C++
devkit takes about 0.03 s on KITTI 00; well under 0.1 s for KITTI and 0.2 s for TUM association + ATE.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import torch

from benchmarks.common import Result, median_time
from dvo.metrics.ate import ate_errors
from dvo.metrics.kitti import segment_errors, summarise
from dvo.metrics.tum import rpe_errors
from dvo.trajectory import associate, read_kitti, read_tum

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
    ]
    threads = torch.get_num_threads()
    results = []
    for name, note, fn in cases:
        default = median_time(fn, repeats=3)
        torch.set_num_threads(1)
        try:
            single = median_time(fn)
        finally:
            torch.set_num_threads(threads)
        extra = {"default_threads": threads, "default_threads_s": default}
        results.append(Result("metrics", name, single, "s", f"1 thread; {note}", extra))
    return results
