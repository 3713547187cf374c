"""A sweep's cells as one SLURM array job (`dvo sweep --launcher slurm`).

Array task `i` runs cell `i` of the sweep's grid (`dvo sweep FILE --cell i`: the same `fit` / `test` as a local
cell, with the same run name), so a re-submitted sweep skips the finished cells and resumes the half-done
ones from their `last.ckpt`; only the unfinished cells' indices are submitted. Each task is requeued on
preemption (`--requeue`); 90 s before its time limit SLURM sends it SIGUSR1 (`--signal=B:USR1@90`), on which
it requeues itself (`scontrol requeue`): the requeue's SIGTERM reaches the training process, which saves at the
end of the running step, and the task starts again from there.
"""

from __future__ import annotations

import os
import shlex
import shutil
import signal
import subprocess
import sys
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

from dvo.errors import ConfigError
from dvo.runner import handling

# The directives of every array job; the sweep file's `slurm:` mapping and `--slurm KEY=VALUE` add or replace.
DEFAULT_DIRECTIVES = {"requeue": None, "open-mode": "append", "signal": "B:USR1@90"}


def parse_directives(items: list[str]) -> dict[str, str | None]:
    """`--slurm` values (`partition=gpu`, `requeue`) as a mapping; a bare key is a flag (None).

    Raises:
        ConfigError: an item is empty or starts with dashes (the key is written without them).
    """
    out: dict[str, str | None] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not key or key.startswith("-"):
            raise ConfigError(f"--slurm {item!r}: write KEY=VALUE with the sbatch option's name without dashes "
                              "(partition=gpu, time=04:00:00, gpus-per-task=1)")
        out[key] = value if sep else None
    return out


def batch_script(job_name: str, cells: list[int], output: Path, cell_command: list[str], fit_args: list[str],
                 directives: dict[str, Any]) -> str:
    """The sbatch script of an array job whose task `i` runs `cell_command --cell i -- fit_args`.

    Args:
        job_name: the job's name (the sweep's).
        cells: the grid indices to run.
        output: the tasks' log, `%A` (job) and `%a` (task) in its name.
        cell_command: the command line of one cell, without `--cell`.
        fit_args: the arguments of every cell's `dvo fit` (after `--`).
        directives: further sbatch options, `{name: value or None for a flag}`.
    """
    merged = {"job-name": job_name, "array": ",".join(map(str, cells)), "output": str(output),
              **DEFAULT_DIRECTIVES, **directives}
    lines = ["#!/bin/bash", f"# dvo sweep {job_name}: one array task per grid cell (dvo/slurm.py)."]
    lines += [f"#SBATCH --{key}" + ("" if value is None else f"={value}") for key, value in merged.items()]
    lines += [
        "set -euo pipefail",
        f"cd {shlex.quote(os.getcwd())}",
        'export OMP_NUM_THREADS="${OMP_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}"',
        "export WANDB_MODE=\"${WANDB_MODE:-offline}\"  # compute nodes rarely reach the internet: `wandb sync` later",
        f'exec {shlex.join(cell_command)} --cell "$SLURM_ARRAY_TASK_ID" -- {shlex.join(fit_args)}'.rstrip(),
    ]
    return "\n".join(lines) + "\n"


def submit(script: Path, wait: bool = False) -> str:
    """`sbatch` the script; returns the job id. With `wait`, returns when every task has ended.

    Raises:
        ConfigError: sbatch is not installed or refused the job (its message quoted).
    """
    if shutil.which("sbatch") is None:
        raise ConfigError("--launcher slurm: `sbatch` is not on PATH (run on a SLURM login node)")
    command = ["sbatch", "--parsable", *(["--wait"] if wait else []), str(script)]
    done = subprocess.run(command, capture_output=True, text=True)
    job = done.stdout.strip().split(";")[0]
    if not job or (done.returncode != 0 and not wait):
        raise ConfigError(f"sbatch {script} refused the job: {done.stderr.strip() or done.stdout.strip()}")
    return job


def requeue_on_warning() -> AbstractContextManager[None]:
    """Inside an array task: SIGUSR1 (the time-limit warning, `--signal=B:USR1@90`) requeues this task, once
    (SLURM may deliver the signal more than once). Outside SLURM nothing changes."""
    job = os.environ.get("SLURM_JOB_ID")
    if job is None:
        return nullcontext()
    requested = False

    def requeue(signum: int, frame: Any) -> None:
        nonlocal requested
        if not requested:
            requested = True
            print(f"dvo: SIGUSR1 (time limit near): requeueing job {job}", file=sys.stderr, flush=True)
            subprocess.run(["scontrol", "requeue", job], check=False)

    return handling(signal.SIGUSR1, requeue)
