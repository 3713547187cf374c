"""Network benchmarks: per-frame latency of `tracking` and `full` at T = 5, 7, 9, 11 (the paper's Table 9),
parameter counts, and streaming over 2,000 frames (frames/s, resident memory).

Per-frame latency is the time of one window forward (batch 1, encoder included, no gradients) divided by
its T-1 new frames: windows chained with one shared frame (StreamingVO's default stride T-1) process each
frame once. The paper width runs at 1280x384 with 1 repeat after a warm-up (0.5 to 1.5 s per frame on 2 shared CPU
cores); the tiny preset (width 1/16, 128x384) with 7, medians. Lengths are interleaved within each repeat.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import torch

from benchmarks.common import Result, median_time
from dvo.model import AdaptiveMemoryVO, StreamingVO

SUITE = "model"
LENGTHS = (5, 7, 9, 11)
PRESETS = {"tiny": (1 / 16, 128, 384, 7), "paper": (1.0, 384, 1280, 1)}  # width, H, W, repeats
PAPER_MS = {"tracking": 12.4, 5: 13.1, 7: 14.4, 9: 16.4, 11: 17.8}  # GTX 1080Ti, per frame
STREAM_FRAMES, STREAM_CHECK = 2000, 500
STREAM_WINDOW = 11
RATIO_TARGET, GROWTH_TARGET = 1.10, 0.02


def _rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def _latency(preset: str) -> list[Result]:
    width, H, W, repeats = PRESETS[preset]
    results, per_frame = [], {}
    for mode in ("tracking", "full"):
        torch.manual_seed(0)
        model = AdaptiveMemoryVO(mode=mode, width=width).eval()
        params = sum(p.numel() for p in model.parameters())
        results.append(Result(SUITE, f"params {preset} {mode}", params, "count", f"width {width:g}"))
        windows = {T: torch.rand(1, T, 3, H, W) for T in LENGTHS}
        times: dict[int, list[float]] = {T: [] for T in LENGTHS}
        with torch.no_grad():
            model(windows[LENGTHS[0]])  # warm-up
            for _ in range(repeats):  # lengths interleaved, so that load from other processes hits all alike
                for T in LENGTHS:
                    times[T].append(median_time(lambda m=model, x=windows[T]: m(x), repeats=1, warmup=0))
        for T in LENGTHS:
            per_frame[mode, T] = 1000 * statistics.median(times[T]) / (T - 1)
            paper = PAPER_MS["tracking" if mode == "tracking" else T]
            results.append(
                Result(
                    SUITE,
                    f"latency {preset} {mode} T={T}",
                    per_frame[mode, T],
                    "ms/frame",
                    f"{W}x{H}, batch 1, median of {repeats}, window time / (T-1); paper {paper} ms (1080Ti)",
                )
            )
    ratio = per_frame["full", 11] / per_frame["full", 5]
    results.append(
        Result(
            SUITE, f"latency ratio {preset} full T=11 / T=5", ratio, "ratio", f"target <= {RATIO_TARGET}, paper 1.36"
        )
    )
    return results


def _streaming() -> list[Result]:
    width, H, W, _ = PRESETS["tiny"]
    torch.manual_seed(0)
    stream = StreamingVO(AdaptiveMemoryVO(width=width), window=STREAM_WINDOW)
    frames = torch.rand(8, 3, H, W)  # cycled: the cost does not depend on the content
    rss, start = {}, time.perf_counter()
    for i in range(1, STREAM_FRAMES + 1):
        stream.push(frames[i % len(frames)])
        if i in (STREAM_CHECK, STREAM_FRAMES):
            rss[i] = _rss_mib()
    fps = STREAM_FRAMES / (time.perf_counter() - start)
    growth = rss[STREAM_FRAMES] / rss[STREAM_CHECK] - 1
    note = f"tiny, {W}x{H}, T={STREAM_WINDOW}, stride {STREAM_WINDOW - 1}"
    return [
        Result(SUITE, f"streaming {STREAM_FRAMES} frames", fps, "frames/s", note),
        Result(SUITE, f"streaming RSS at frame {STREAM_CHECK}", rss[STREAM_CHECK], "MiB", "whole process"),
        Result(SUITE, f"streaming RSS at frame {STREAM_FRAMES}", rss[STREAM_FRAMES], "MiB", "whole process"),
        Result(SUITE, "streaming RSS growth 500 -> 2000", 100 * growth, "%", f"target < {100 * GROWTH_TARGET:g} %"),
        Result(SUITE, "streaming cache", stream.cache_nbytes / 2**20, "MiB", "feature ring + pose ring + last frame"),
    ]


def run() -> list[Result]:
    return _latency("tiny") + _streaming() + _latency("paper")
