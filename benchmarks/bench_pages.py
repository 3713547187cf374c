"""Training steps with PyTorch's CPU tensors on transparent huge pages (`THP_MEM_ALLOC_ENABLE`, which `dvo`
sets unless the environment does) against without: step time and minor page faults per step.

A training step allocates its activations and gradients afresh (PyTorch's CPU allocator keeps nothing), and
glibc takes each large block (above its mmap threshold, which adapts up to 32 MiB) from the kernel and gives it
back, so its pages come new every step: the kernel faults them in and zeroes them, 4 KiB at a time. With
`THP_MEM_ALLOC_ENABLE=1` PyTorch aligns blocks of 2 MiB and more to 2 MiB and asks for huge pages (`madvise`),
which the kernel faults in 2 MiB at a time. The variable is read once when torch starts, so each
setting runs in its own process (`python -m benchmarks.bench_pages CASE`), the two alternating which goes
first; one thread each; the ratio is the median of the per-repeat ratios of the median step times.

A step: the training augmentation (flip, colour jitter) of uint8 frames, the network, a squared loss of its
poses, backward and AdamW. Cases: the TUM probes' stage 1 (`tracking`, width 1/8, batch 32 frame pairs of
256x384) and the demo's stage 2 (`full`, width 1/8, batch 8 windows of 11 frames of 64x192).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time

import torch

from benchmarks.common import Result

SUITE = "pages"
CASES = {"stage 1 256x384": ("tracking", 32, 2, 256, 384), "stage 2 64x192": ("full", 8, 11, 64, 192)}
WARMUP, STEPS, REPEATS = 2, 5, 3


def _child(case: str) -> dict[str, float]:
    """Median step time (s) and minor page faults per step of `case` in this process."""
    from dvo.data.augment import Augmentation
    from dvo.model import AdaptiveMemoryVO

    mode, batch, length, height, width = CASES[case]
    torch.set_num_threads(1)
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(mode=mode, width=0.125).train()
    augmentation = Augmentation()
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-4)
    eye = torch.eye(4, dtype=torch.float64)
    frames = {"images": torch.randint(0, 256, (batch, length, 3, height, width), dtype=torch.uint8),
              "poses": eye.repeat(batch, length, 1, 1), "rel_poses": eye.repeat(batch, length - 1, 1, 1),
              "intrinsics": torch.eye(3).repeat(batch, 1, 1)}
    seconds, faults = [], []
    for step in range(WARMUP + STEPS):
        before, start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.perf_counter()
        out = model(augmentation(frames)["images"])
        loss = out.rel_vec.square().mean() + out.abs_vec.square().mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        if step >= WARMUP:
            seconds.append(time.perf_counter() - start)
            faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
    return {"seconds": statistics.median(seconds), "faults": statistics.median(faults)}


def _measure(case: str, huge: bool) -> dict[str, float]:
    env = {**os.environ, "THP_MEM_ALLOC_ENABLE": "1" if huge else "0", "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-m", "benchmarks.bench_pages", case], env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def run() -> list[Result]:
    results = []
    for case in CASES:
        runs: dict[bool, list[dict[str, float]]] = {False: [], True: []}
        for repeat in range(REPEATS):
            for huge in (False, True) if repeat % 2 == 0 else (True, False):
                runs[huge].append(_measure(case, huge))
        ratios = [off["seconds"] / on["seconds"] for off, on in zip(runs[False], runs[True], strict=True)]
        note = f"median step of {STEPS} after {WARMUP}, 1 thread, median of {REPEATS} repeats"
        for huge, label in ((False, "4 KiB pages"), (True, "huge pages")):
            results.append(Result(SUITE, f"{case} step, {label}", statistics.median(r["seconds"] for r in runs[huge]),
                                  "s", note, {"seconds": [r["seconds"] for r in runs[huge]]}))
            results.append(Result(SUITE, f"{case} page faults per step, {label}",
                                  statistics.median(r["faults"] for r in runs[huge]), "count", "minor faults"))
        results.append(Result(SUITE, f"{case} speed-up of huge pages", statistics.median(ratios), "ratio",
                              "4 KiB step / huge-page step, median of the per-repeat ratios", {"ratios": ratios}))
    return results


if __name__ == "__main__":
    print(json.dumps(_child(sys.argv[1])))
