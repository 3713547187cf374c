"""`generate`: render whole datasets, one job per sequence, in worker processes, resumable.

While it runs, `out/.rendered/` holds its settings and a mark per sequence written, so an interrupted
render resumes with the same settings only; workers end with the process that started them. `check_out`
refuses an output folder that is a file or holds data, and `one_thread` renders on one torch thread
(also `dvo.render.flow.generate_flow`).
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing
import os
import shutil
import signal
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import torch

from dvo.datasets import SYNTHETIC_LAYOUTS, synthetic_layout
from dvo.errors import ConfigError
from dvo.render.sequence import SEED_STRIDE, SyntheticSequence, make_sequence

LAYOUTS = SYNTHETIC_LAYOUTS  # `dvo synth --layout`: the datasets of `dvo.datasets` with a synthetic layout


def generate(out: str | Path, layout: str, sequences: int, frames: int, size: tuple[int, int], seed: int,
             motion: str, textureless_fraction: float = 0.0, workers: int | None = None,
             force: bool = False, room_objects: int | None = None, resume: bool = False,
             render_step: int = 1) -> list[Path]:
    """Render `sequences` sequences of `frames` frames into `out` in the KITTI or TUM layout.

    Sequence i is named `NN` = `i:02d` and uses seed `seed * SEED_STRIDE + i`; `room_objects`, `render_step`
    (write every k-th frame only): see `make_sequence`. Returns the folders written by this call.
    While it runs, `out/.rendered/` holds its settings and a mark for each sequence written (removed when all
    are). With `resume`, an `out` that an interrupted `generate` left keeps the sequences it marked and the
    others are rendered again; an `out` without marks is treated as without `resume`.
    Each sequence renders on one torch thread: the per-frame tensors are small, and on a loaded machine
    several threads spend far more time synchronising than computing (measured 20x slower on 2 busy
    cores). Sequences render in parallel in `workers` processes (default: one per core, at most one per
    sequence); the output does not depend on the count.

    Raises:
        ConfigError: `out` is a file, or a non-empty folder and not `force` (`check_out`).
    """
    out = Path(out)
    settings = {"layout": layout, "sequences": sequences, "frames": frames, "size": list(size), "seed": seed,
                "motion": motion, "textureless_fraction": textureless_fraction, "room_objects": room_objects,
                "render_step": render_step}
    record = out / RENDERED_DIR / SETTINGS_FILE
    if resume and record.is_file():
        _check_resumed(record, settings)
    else:
        if resume and not force and out.is_dir() and any(out.iterdir()):
            raise ConfigError(f"{out}: no interrupted render to resume there (no {RENDERED_DIR}/{SETTINGS_FILE}: "
                              "finished, or not written by dvo synth)")
        check_out(out, force)
        shutil.rmtree(record.parent, ignore_errors=True)  # marks of another render into a forced `out`
        record.parent.mkdir(parents=True)
        record.write_text(json.dumps(settings))
    jobs = [(out, layout, i, frames, tuple(size), motion, seed * SEED_STRIDE + i, textureless_fraction, room_objects,
             render_step) for i in range(sequences) if not _rendered(out, i).is_file()]
    workers = min(len(jobs), workers or os.cpu_count() or 1)
    if workers <= 1:
        folders = [_render_job(job) for job in jobs]
    else:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_end_with_parent, initargs=(os.getpid(),)) as pool:
            folders = list(pool.map(_render_job, jobs))
    shutil.rmtree(out / RENDERED_DIR, ignore_errors=True)
    return folders


RENDERED_DIR = ".rendered"  # `generate`'s settings and marks of the sequences written, while it runs
SETTINGS_FILE = "settings.json"
SETTING_DEFAULTS = {"render_step": 1}  # settings that renders of earlier versions did not record


def _check_resumed(record: Path, settings: dict) -> None:
    """Refuse to resume a `generate` into a folder that one with other settings left."""
    try:
        before = json.loads(record.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(f"{record}: unreadable settings of an interrupted render ({err})") from None
    changed = sorted(key for key in settings if before.get(key, SETTING_DEFAULTS.get(key)) != settings[key])
    if changed:
        raise ConfigError(f"{record.parent.parent}: an interrupted render with other settings is there "
                          f"({', '.join(f'{k} {before.get(k)} -> {settings[k]}' for k in changed)}); "
                          "render elsewhere, or --force without resuming")


def _rendered(out: Path, i: int) -> Path:
    """The mark of `generate`'s sequence i in `out`, written once the sequence is."""
    return out / RENDERED_DIR / f"{i}"


PR_SET_PDEATHSIG = 1  # prctl(2): the signal this process gets when the thread that started it ends


def _end_with_parent(parent: int) -> None:
    """Render workers' initializer: end when `parent`, the process that started them, ends however it ends (a
    `dvo fit` or `dvo synth` stopped with SIGTERM or SIGKILL mid-render), instead of waiting for jobs forever.
    Linux: the kernel sends the worker SIGTERM (`PR_SET_PDEATHSIG`); elsewhere nothing is set up."""
    if not sys.platform.startswith("linux"):
        return
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # it ended before the line above
        os._exit(1)


def _render_job(job: tuple) -> Path:
    """Render, write and mark one sequence of `generate`: (out, layout, i, frames, size, motion, seed, fraction,
    room_objects, render_step)."""
    out, layout, i, frames, size, motion, seed, fraction, room_objects, render_step = job
    with one_thread():
        sequence = make_sequence(frames, size, motion, seed, fraction, room_objects, render_step)
        folder = _write(out, layout, i, sequence)
    _rendered(out, i).touch()  # `generate` made the folder before the first job
    return folder


@contextmanager
def one_thread() -> Iterator[None]:
    """Run the block on one torch thread (see `generate`), restoring the thread count after it."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def _write(out: Path, layout: str, i: int, sequence: SyntheticSequence) -> Path:
    """Write sequence number i in `layout`."""
    return synthetic_layout(layout).write(out, i, sequence)




def check_out(out: Path, force: bool) -> bool:
    """Refuse an `out` that is a file, or a non-empty folder unless `force`; True if it holds anything.

    A dataset root pointed at by mistake (real KITTI sequences, their poses) is never written into silently.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: --out is a file, not a folder")
    if not out.is_dir() or not any(out.iterdir()):
        return False
    if not force:
        raise ConfigError(f"{out}: --out is not empty (--force writes into it, replacing same-named files)")
    return True
