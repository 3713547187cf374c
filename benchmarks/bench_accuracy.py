"""Time to accuracy: steps and seconds until the network reads motion, the paper's loss against the standardised.

Stage 1 of the demo recipe (`conf/stages/demo_pairs.yaml`: Tracking on random pairs, the demo's data, a
random encoder) is trained twice, identical but for `model.init_args.loss` (`paper`, the code's default:
plain norms with k = 100 on the network's standardised outputs; `standardized`, the demo's: squared errors
in units of the data's spread), for `MAX_STEPS` steps with a validation every `VAL_EVERY` steps. Each
run's `results.json` records `time_to_accuracy`: the step and the seconds (of training and validation) of
the first validation at which both the per-frame speed and the yaw-rate correlation on the validation
sequences reach 0.9 (`dvo.lit.callbacks.ACCURACY_TARGET`); a run that never does reports NaN and its final
correlations. The two runs go in parallel, sharing the cores (`dvo.runner.shared_cores`), so their seconds
compare.

The runs live in `benchmarks/runs/` and resume, so an interrupted `make bench` continues them.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from benchmarks.common import Result
from dvo.runner import RunSpec, execute, shared_cores

SUITE = "accuracy"
ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "conf" / "stages" / "demo_pairs.yaml"
RUNS = Path(__file__).resolve().parent / "runs"
MAX_STEPS, VAL_EVERY = 1500, 100  # the demo stage 1 length (the cosine schedule ends there)
LOSSES = ("paper", "standardized")


def _spec(loss: str) -> RunSpec:
    return RunSpec(name=f"accuracy-{loss}", configs=[str(PRESET)], runs_dir=str(RUNS), test=False,
                   overrides={"model.init_args.loss": loss, "trainer.max_steps": MAX_STEPS,
                              "trainer.val_check_interval": VAL_EVERY, "trainer.enable_progress_bar": False,
                              "wandb": False})


def _rows(loss: str, results: dict) -> list[Result]:
    fit = results.get("fit", {})
    reached = fit.get("time_to_accuracy") or {}
    val = fit.get("val", {})
    note = (f"stage 1 of the demo (conf/stages/demo_pairs.yaml), loss {loss}, first validation (every {VAL_EVERY} "
            f"steps) with val speed and yaw-rate correlation >= 0.9; NaN: not within {MAX_STEPS} steps "
            f"(final speed_corr {val.get('val/speed_corr', math.nan):.3f}, "
            f"yaw_corr {val.get('val/yaw_corr', math.nan):.3f})")
    return [Result(SUITE, f"steps to accuracy, {loss} loss", float(reached.get("step", math.nan)), "steps", note),
            Result(SUITE, f"seconds to accuracy, {loss} loss", float(reached.get("seconds", math.nan)), "s", note)]


def run() -> list[Result]:
    specs = [_spec(loss) for loss in LOSSES]
    with shared_cores(len(specs)) as threads, ThreadPoolExecutor(len(specs)) as pool:
        results = list(pool.map(execute, specs))
        threads = threads or os.environ.get("OMP_NUM_THREADS", "")
    rows = [row for loss, result in zip(LOSSES, results, strict=True) for row in _rows(loss, result)]
    for row in rows:
        row.extra["threads_per_run"] = threads
    return rows
