"""SE(3) / SO(3) maps of `dvo.geometry` (exp and log through kornia's `So3` / `Se3`, inverse and composition as
matrices) and what kornia's `Se3` inverse and composition would cost, alone and in a whole training step.

Speed: median over interleaved repeats at the network's batch (4 windows x 10 motions = 40) and at a
whole-sequence batch (4,500 poses, KITTI 00), float32 on the CPU, one thread; ratio = kornia time / ours.
Training step: the demo preset's network and loss (conf/model/demo.yaml: width 1/8, full mode, standardised loss,
flip and jitter) on 8 windows of 11 random 64x192 frames, each window's poses made relative as
`dvo.data.windows` does, augmentation, forward, loss, backward and an AdamW step; once with `dvo.geometry` as it is,
once with kornia's `Se3` for `inverse` and `compose` in every module that calls them.
Precision: float32 results against a float64 evaluation, for random rotations up to pi, at 1e-7 rad, and
near pi (pi - 1e-4).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import torch
from jsonargparse import ArgumentParser
from kornia.geometry.liegroup import Se3

from benchmarks.common import Result
from dvo import geometry as g
from dvo.lit.vo_module import VOModule
from dvo.yamlfile import read_mapping

SUITE = "geometry"
BATCHES = (40, 4500)
REPEATS = 25
STEP_REPEATS = 7
DEMO_MODEL = Path(__file__).parents[1] / "conf" / "model" / "demo.yaml"


def _interleaved(fns: dict[str, Callable[[], object]], repeats: int = REPEATS) -> dict[str, float]:
    """Median seconds of each function, the repeats interleaved (load from other processes hits all alike)."""
    for fn in fns.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def _kornia_inverse(T: torch.Tensor) -> torch.Tensor:
    return Se3.from_matrix(T).inverse().matrix()


def _kornia_compose(T_a_b: torch.Tensor, T_b_c: torch.Tensor) -> torch.Tensor:
    return (Se3.from_matrix(T_a_b) * Se3.from_matrix(T_b_c)).matrix()


def _maps() -> dict[str, Callable[[torch.Tensor], torch.Tensor]]:
    """name -> dvo's map on its input: so3_exp (B,3), se3_exp (B,6), so3_log (B,3,3), se3_log, se3_inverse and
    se3_compose (B,4,4; a pose composed with itself)."""
    return {"so3_exp": g.so3_exp, "se3_exp": g.se3_exp, "so3_log": g.so3_log, "se3_log": g.se3_log,
            "se3_inverse": g.inverse, "se3_compose": lambda T: g.compose(T, T)}


KORNIA_MATRIX_MAPS: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
    "se3_inverse": _kornia_inverse, "se3_compose": lambda T: _kornia_compose(T, T)}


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


@contextmanager
def _kornia_matrices() -> Iterator[None]:
    """Inside, every `dvo` module's `inverse` and `compose` (those of `dvo.geometry` itself included) are kornia's."""
    swapped = {g.inverse: _kornia_inverse, g.compose: _kornia_compose}
    homes = [(module, name, value) for module in list(sys.modules.values())
             if getattr(module, "__name__", "").startswith("dvo")
             for name, value in vars(module).items() if callable(value) and value in swapped]
    for module, name, value in homes:
        setattr(module, name, swapped[value])
    try:
        yield
    finally:
        for module, name, value in homes:
            setattr(module, name, value)


def _demo_step() -> Callable[[], None]:
    """One training step of the demo's model on random windows (module docstring)."""
    parser = ArgumentParser()
    parser.add_argument("--model", type=VOModule)
    model = parser.instantiate_classes(parser.parse_object({"model": read_mapping(DEMO_MODEL)})).model
    model.train()
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    B, T = 8, 11
    motion = torch.cat([torch.randn(B, T - 1, 3, generator=generator) * torch.tensor([0.05, 0.02, 1.0]),
                        torch.randn(B, T - 1, 3, generator=generator) * 0.01], -1).double()
    T_w_c = g.integrate(g.pose_from_vec(motion))
    images = torch.randint(0, 256, (B, T, 3, 64, 192), generator=generator, dtype=torch.uint8)
    intrinsics = torch.tensor([[120.0, 0.0, 96.0], [0.0, 120.0, 32.0], [0.0, 0.0, 1.0]]).expand(B, 3, 3)

    def step() -> None:
        windows = [(g.compose(g.inverse(T_w_c[b, 0]), T_w_c[b]), g.relative_poses(T_w_c[b])) for b in range(B)]
        batch = {"images": images, "poses": torch.stack([w[0] for w in windows]).float(),
                 "rel_poses": torch.stack([w[1] for w in windows]).float(), "intrinsics": intrinsics,
                 "dataset": ["kitti"] * B}
        losses, _ = model.model_step(model.augmentation(batch, train=True))
        optimizer.zero_grad()
        losses["total"].backward()
        optimizer.step()

    return step


def _training_step() -> list[Result]:
    step = _demo_step()

    def with_kornia() -> None:
        with _kornia_matrices():
            step()

    t = _interleaved({"ours": step, "kornia": with_kornia}, STEP_REPEATS)
    note = "demo model, 8 x 11 frames at 64x192, CPU, 1 thread"
    return [Result(SUITE, "demo training step ours", t["ours"] * 1e3, "ms", note),
            Result(SUITE, "demo training step kornia inverse/compose / ours", t["kornia"] / t["ours"], "ratio", note)]


def run() -> list[Result]:
    results = []
    maps = _maps()
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one thread: intra-op parallelism on a shared 2-core machine made timings erratic
    for B in BATCHES:
        inputs = _inputs(B, None, torch.float32)
        for name, ours in maps.items():
            x = inputs[name]
            fns = {"ours": lambda f=ours, x=x: f(x)}
            if name in KORNIA_MATRIX_MAPS:
                fns["kornia"] = lambda f=KORNIA_MATRIX_MAPS[name], x=x: f(x)
            t = _interleaved(fns)
            results.append(Result(SUITE, f"{name} B={B} ours", t["ours"] * 1e6, "us", "float32, CPU, 1 thread"))
            if "kornia" in t:
                results.append(Result(SUITE, f"{name} B={B} kornia / ours", t["kornia"] / t["ours"], "ratio",
                                      "> 1: ours faster"))
    results += _training_step()
    torch.set_num_threads(threads)
    for label, angle in (("random", None), ("1e-7 rad", 1e-7), ("pi - 1e-4", math.pi - 1e-4)):
        exact = _inputs(1000, angle, torch.float64)
        single = {k: v.float() for k, v in exact.items()}
        for name, ours in maps.items():
            if angle is not None and angle < 1 and name.endswith("log"):
                continue  # log at a tiny angle: the matrices round to the identity in float32
            reference = ours(exact[name])
            for who, fn in (("ours", ours), ("kornia", KORNIA_MATRIX_MAPS.get(name))):
                if fn is not None:
                    error = (fn(single[name]).double() - reference).abs().max().item()
                    results.append(Result(SUITE, f"{name} {label} {who} max error", error, "abs",
                                          "float32 against float64"))
    return results
