"""SE(3) / SO(3) maps: `dvo.geometry` against kornia's Lie groups (`So3`, `Se3`), side by side.

Speed: median over interleaved repeats of exp, log, inverse and compose, at the network's batch (4 windows x 10
motions = 40) and at a whole-sequence batch (4,500 poses, KITTI 00), float32 on the CPU, one thread; ratio = kornia
time / ours.
Precision: float32 results against a float64 evaluation, for random rotations up to pi, at 1e-7 rad, and
log near pi (pi - 1e-4). Which one `dvo.geometry` uses follows from these figures (its module docstring).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import torch
from kornia.geometry.liegroup import Se3, So3

from benchmarks.common import Result
from dvo import geometry as g

SUITE = "geometry"
BATCHES = (40, 4500)
REPEATS = 25


def _interleaved(fns: dict[str, Callable[[], object]]) -> dict[str, float]:
    """Median seconds of each function, the repeats interleaved (load from other processes hits all alike)."""
    for fn in fns.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(REPEATS):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def _maps() -> dict[str, tuple[Callable[[torch.Tensor], torch.Tensor], Callable[[torch.Tensor], torch.Tensor]]]:
    """name -> (ours, kornia's), each on its input: so3_exp (B,3), se3_exp (B,6), so3_log (B,3,3), se3_log,
    se3_inverse and se3_compose (B,4,4; a pose composed with itself): kornia's from and to matrices included, as
    `dvo.geometry`'s callers hold matrices."""
    return {
        "so3_exp": (g.so3_exp, lambda w: So3.exp(w).matrix()),
        "se3_exp": (g.se3_exp, lambda xi: Se3.exp(xi).matrix()),
        "so3_log": (g.so3_log, lambda R: So3.from_matrix(R).log()),
        "se3_log": (g.se3_log, lambda T: Se3.from_matrix(T).log()),
        "se3_inverse": (g.inverse, lambda T: Se3.from_matrix(T).inverse().matrix()),
        "se3_compose": (lambda T: g.compose(T, T), lambda T: (Se3.from_matrix(T) * Se3.from_matrix(T)).matrix()),
    }


def _inputs(B: int, angle: float | None, dtype: torch.dtype) -> dict[str, torch.Tensor]:
    """Inputs of each map: random twists with rotation angles uniform in (0, pi) (or exactly `angle`)."""
    generator = torch.Generator().manual_seed(0)
    axis = torch.nn.functional.normalize(torch.randn(B, 3, generator=generator, dtype=torch.float64), dim=-1)
    theta = torch.rand(B, 1, generator=generator, dtype=torch.float64) * math.pi if angle is None else \
        torch.full((B, 1), angle, dtype=torch.float64)
    omega, rho = axis * theta, torch.randn(B, 3, generator=generator, dtype=torch.float64)
    xi = torch.cat([rho, omega], -1)
    poses = g.se3_exp(xi)
    inputs = {"so3_exp": omega, "se3_exp": xi, "so3_log": g.so3_exp(omega), "se3_log": poses, "se3_inverse": poses,
              "se3_compose": poses}
    return {k: v.to(dtype) for k, v in inputs.items()}


def run() -> list[Result]:
    results = []
    maps = _maps()
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one thread: intra-op parallelism on a shared 2-core machine made timings erratic
    for B in BATCHES:
        inputs = _inputs(B, None, torch.float32)
        for name, (ours, theirs) in maps.items():
            x = inputs[name]
            t = _interleaved({"ours": lambda f=ours, x=x: f(x), "kornia": lambda f=theirs, x=x: f(x)})
            results.append(Result(SUITE, f"{name} B={B} ours", t["ours"] * 1e6, "us", "float32, CPU, 1 thread"))
            results.append(Result(SUITE, f"{name} B={B} kornia / ours", t["kornia"] / t["ours"], "ratio",
                                  "> 1: ours faster"))
    torch.set_num_threads(threads)
    for label, angle in (("random", None), ("1e-7 rad", 1e-7), ("pi - 1e-4", math.pi - 1e-4)):
        exact = _inputs(1000, angle, torch.float64)
        single = {k: v.float() for k, v in exact.items()}
        for name, (ours, theirs) in maps.items():
            if angle is not None and angle < 1 and name.endswith("log"):
                continue  # log at a tiny angle: the matrices round to the identity in float32
            reference = ours(exact[name])
            for who, fn in (("ours", ours), ("kornia", theirs)):
                error = (fn(single[name]).double() - reference).abs().max().item()
                results.append(Result(SUITE, f"{name} {label} {who} max error", error, "abs",
                                      "float32 against float64"))
    return results
