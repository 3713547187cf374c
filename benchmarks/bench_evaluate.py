"""`dvo evaluate` against `evo_ape` as whole processes on the same pairs: wall time and peak RSS.

Each tool runs as its own process (`dvo evaluate --gt GT --est EST --format F`, `evo_ape F GT EST -a`,
the same SE(3)-aligned ATE; dvo also computes drift or RPE and the motion correlations), after one
warm-up run each, `REPEATS` times, interleaved (the order alternates), on the real files of
../shared/data: KITTI 09 ground truth against a perturbed copy of itself (the issue's case), KITTI 00
against ORB-SLAM2, TUM fr1/rpy ground truth against a perturbed copy, TUM fr2/desk against ORB-SLAM2.
Wall time is the median; peak RSS is each process's `ru_maxrss` (`RUSAGE_CHILDREN` of a small launcher),
median over runs.
The goal: `dvo evaluate` no slower than `evo_ape`, ratios <= 1.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.common import Result

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
BIN = Path(sys.executable).parent
REPEATS = 7
NOISE = 0.05  # m, std of the position noise of the perturbed copies


def _perturbed(source: Path, target: Path, fmt: str) -> Path:
    """`source` with Gaussian noise on every position (seed 0), written to `target` in the same format."""
    table = np.loadtxt(source, comments="#", ndmin=2)
    columns = [3, 7, 11] if fmt == "kitti" else [1, 2, 3]
    table[:, columns] += np.random.default_rng(0).normal(0.0, NOISE, size=(len(table), 3))
    np.savetxt(target, table, fmt="%.17g")
    return target


# Runs one command from a small Python process and reports its wall time and peak RSS. A child started
# straight from this process would report this process's RSS (torch is imported here): on Linux the peak
# RSS of a vfork-spawned child includes its parent's until the exec.
_LAUNCHER = (
    "import resource, subprocess, sys, time; start = time.perf_counter(); "
    "subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, check=True); "
    "print(time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
)


def _run(command: list[str]) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MiB) of one run of `command`, its output discarded."""
    done = subprocess.run([sys.executable, "-c", _LAUNCHER, *command], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    wall, kib = done.stdout.split()
    return float(wall), float(kib) / 1024  # ru_maxrss is in KiB on Linux


def _compare(commands: dict[str, list[str]]) -> dict[str, tuple[float, float]]:
    """tool -> (median wall s, median peak RSS MiB) over `REPEATS` interleaved runs after a warm-up."""
    runs: dict[str, list[tuple[float, float]]] = {tool: [] for tool in commands}
    for command in commands.values():
        _run(command)
    for k in range(REPEATS):
        for tool in list(commands)[:: 1 if k % 2 == 0 else -1]:
            runs[tool].append(_run(commands[tool]))
    return {tool: tuple(statistics.median(x) for x in zip(*r, strict=True)) for tool, r in runs.items()}


def run() -> list[Result]:
    evo_ape, dvo = BIN / "evo_ape", BIN / "dvo"
    if not evo_ape.is_file():
        print(f"bench_evaluate: skipped: {evo_ape} not found (pip install evo, or -e '.[dev]')", file=sys.stderr)
        return []
    if not SHARED.is_dir():
        print(f"bench_evaluate: skipped: the real trajectories of {SHARED.resolve()} are missing", file=sys.stderr)
        return []
    trajectories = SHARED / "trajectories"
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        rpy = SHARED / "tum" / "rgbd_dataset_freiburg1_rpy" / "groundtruth.txt"
        kitti_09 = trajectories / "kitti_gt" / "09.txt"
        cases = [
            ("KITTI 09 gt vs perturbed (1,591 poses)", "kitti", kitti_09,
             _perturbed(kitti_09, Path(tmp) / "09.txt", "kitti")),
            ("KITTI 00 ORB-SLAM2 (4,541 poses)", "kitti", trajectories / "kitti_gt" / "00.txt",
             trajectories / "estimates" / "KITTI_00_ORB.txt"),
            ("TUM fr1/rpy gt vs perturbed (2,742 poses)", "tum", rpy, _perturbed(rpy, Path(tmp) / "rpy.txt", "tum")),
            ("TUM fr2/desk ORB-SLAM2 (20,957 gt / 2,893 est poses)", "tum",
             trajectories / "estimates" / "fr2_desk_groundtruth.txt", trajectories / "estimates" / "fr2_desk_ORB.txt"),
        ]
        for name, fmt, gt, est in cases:
            measured = _compare({
                "dvo": [str(dvo), "evaluate", "--gt", str(gt), "--est", str(est), "--format", fmt],
                "evo": [str(evo_ape), fmt, str(gt), str(est), "-a"],
            })
            (dvo_s, dvo_mib), (evo_s, evo_mib) = measured["dvo"], measured["evo"]
            extra = {"dvo_s": dvo_s, "evo_s": evo_s, "dvo_mib": dvo_mib, "evo_mib": evo_mib, "runs": REPEATS}
            results += [
                Result("evaluate", f"wall dvo/evo_ape, {name}", dvo_s / evo_s, "ratio",
                       f"dvo evaluate {dvo_s:.3f} s, evo_ape -a {evo_s:.3f} s; median of {REPEATS}, interleaved; "
                       "target <= 1", extra),
                Result("evaluate", f"peak RSS dvo/evo_ape, {name}", dvo_mib / evo_mib, "ratio",
                       f"dvo evaluate {dvo_mib:.0f} MiB, evo_ape -a {evo_mib:.0f} MiB", extra),
            ]
    return results
