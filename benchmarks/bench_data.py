"""Data loading: KITTI loader frames/s on the real sequence 06 sample, cold (PNG decode + resize) and from
the frame cache, with 0 and 2 DataLoader workers; the cache speed-up; `dvo synth` time of the demo set; the
renderer's ms/frame in a furnished room against testing every box on every ray; the photometric jitter of a
training batch against kornia.enhance's four adjustments over the whole batch."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from benchmarks.common import Result, median_time
from dvo.data import kitti
from dvo.data.augment import Augmentation
from dvo.data.cache import FrameCache
from dvo.data.sequence import SequenceReader
from dvo.data.windows import WindowDataset
from dvo.render import generate, make_sequence, render
from tests.reference import kornia_jitter, nearest_boxes

KITTI_ROOT = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti" / "dataset"
SIZES = ((384, 1280), (192, 640))
WORKERS = (0, 2)
SEQ_LEN = 5  # windows laid end to end (stride = SEQ_LEN), so each frame is read once per pass
DEMO = {"layout": "kitti", "sequences": 3, "frames": 300, "size": (64, 192), "seed": 0, "motion": "car"}
REPEATS = 3
RENDER_SIZES = ((128, 192), (256, 384))
RENDER_FRAMES = 5  # frames of one furnished room's path, each timed
JITTER_BATCH = (32, 2)  # windows x frames of a stage-1 batch (random pairs)


def _frames_per_second(reader: SequenceReader, workers: int) -> float:
    windows = WindowDataset([reader], SEQ_LEN, stride=SEQ_LEN)
    loader = DataLoader(windows, batch_size=1, num_workers=workers)

    def one_pass() -> None:
        for _ in loader:
            pass

    return len(windows) * SEQ_LEN / median_time(one_pass, repeats=REPEATS)


def _loader_results() -> list[Result]:
    sequence = kitti.read_sequence(KITTI_ROOT, "06", camera="image_0")
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = FrameCache(tmp)
        for H, W in SIZES:
            start = time.perf_counter()
            cached = cache.reader(sequence, (H, W))
            build = time.perf_counter() - start
            results.append(Result("data", f"kitti cache build {W}x{H}", len(sequence) / build, "frames/s",
                                  "real 06, 51 grey 1226x370 PNG"))
            for workers in WORKERS:
                cold = _frames_per_second(SequenceReader(sequence, (H, W)), workers)
                warm = _frames_per_second(cached, workers)
                note = f"real 06, windows of {SEQ_LEN}, {workers} workers (worker start-up included)"
                results += [Result("data", f"kitti loader cold {W}x{H} w{workers}", cold, "frames/s", note),
                            Result("data", f"kitti loader cached {W}x{H} w{workers}", warm, "frames/s", note),
                            Result("data", f"kitti cache speed-up {W}x{H} w{workers}", warm / cold, "ratio", note)]
    return results


def _synth_result() -> Result:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate(tmp, **DEMO)
        seconds = time.perf_counter() - start
    H, W = DEMO["size"]
    return Result("data", "dvo synth demo set", seconds, "s",
                  f"{DEMO['sequences']} x {DEMO['frames']} frames at {W}x{H}, car, KITTI layout; target < 60 s")


def _seconds_per_frame(cast, sequence) -> float:
    """Median time of `cast(scene, T_w_c, K, size)` over `RENDER_FRAMES` poses of the sequence's path, per frame."""
    K, poses = torch.from_numpy(sequence.intrinsics), torch.from_numpy(sequence.poses[::3])
    return median_time(lambda: [cast(sequence.scene, T, K, sequence.size) for T in poses], repeats=REPEATS) / len(poses)


def _render_results() -> list[Result]:
    results = []
    for H, W in RENDER_SIZES:
        sequence = make_sequence(3 * RENDER_FRAMES, (H, W), "handheld", 11000, room_objects=48)
        culled, brute = _seconds_per_frame(render, sequence), _seconds_per_frame(nearest_boxes, sequence)
        note = f"furnished room (48 boxes), {RENDER_FRAMES} frames of its path, one thread"
        results += [Result("data", f"render room {W}x{H}", 1000 * culled, "ms/frame", note),
                    Result("data", f"render room {W}x{H} vs every box on every ray", brute / culled, "ratio",
                           note + "; the brute force finds the nearest hits only, without shading")]
    return results


def _jitter_seconds(H: int, W: int) -> tuple[float, float]:
    """Median seconds of `Augmentation`'s jitter of a batch of HxW frames, and of kornia's four adjustments."""
    images = torch.rand(*JITTER_BATCH, 3, H, W, generator=torch.Generator().manual_seed(0))
    frames = images.flatten(0, 1)
    factors = [torch.full((len(frames),), value) for value in (0.05, 1.1, 0.9, 0.03)]
    jitter = Augmentation(flip_p=0.0)
    ours = median_time(lambda: jitter({"images": images}), repeats=REPEATS)
    return ours, median_time(lambda: kornia_jitter(frames, *factors), repeats=REPEATS)


def _jitter_results() -> list[Result]:
    results = []
    note = f"{JITTER_BATCH[0]} windows x {JITTER_BATCH[1]} frames, float32, CPU, {torch.get_num_threads()} threads"
    for H, W in RENDER_SIZES:
        ours, kornia = _jitter_seconds(H, W)
        results += [Result("data", f"jitter batch {W}x{H}", 1000 * ours, "ms", note),
                    Result("data", f"jitter batch {W}x{H} vs kornia's four passes", kornia / ours, "ratio", note)]
    return results


def run() -> list[Result]:
    results = _loader_results() if KITTI_ROOT.is_dir() else []
    return [*results, _synth_result(), *_render_results(), *_jitter_results()]
