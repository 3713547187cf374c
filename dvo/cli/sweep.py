"""`dvo sweep conf/sweeps/NAME.yaml`: a grid of runs, resumable, with a summary table.

    dvo sweep FILE [--runs-dir runs] [--jobs N] [--dry-run] [--launcher local|slurm] [--slurm KEY=VALUE]
                   [--wait] [--collect] [-- DVO_FIT_ARGUMENTS...]

The sweep file's format, the run names and the resumption: `dvo.sweep`. Arguments after `--` go to every
cell's `dvo fit`; they are checked, with every cell's options, before any cell starts.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Collection
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from dvo.atomic import write_text
from dvo.errors import ConfigError, DvoError, RunInUseError
from dvo.runner import RunSpec, check_options, execute, forward_sigterm, is_finished, shared_cores
from dvo.slurm import batch_script, parse_directives, requeue_on_warning, submit
from dvo.sweep import Sweep, summary_rows, write_summary

FIT_ARGUMENTS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep", help="sweep file, e.g. conf/sweeps/seq_len.yaml")
    parser.add_argument("--runs-dir", default="runs", help="folder of the run directories")
    parser.add_argument("--jobs", type=int, default=1, help="cells run in parallel (each gets cores // jobs threads)")
    parser.add_argument("--dry-run", action="store_true", help="print the cells' commands and exit")
    parser.add_argument("--launcher", choices=("local", "slurm"), default="local",
                        help="local processes, or one SLURM array job (sbatch) of the unfinished cells")
    parser.add_argument("--slurm", action="append", default=[], metavar="KEY=VALUE",
                        help="an sbatch option of the array job (partition=gpu, time=04:00:00); repeatable, after "
                             "the sweep file's `slurm:`")
    parser.add_argument("--wait", action="store_true", help="--launcher slurm: wait for the job, then summarise")
    parser.add_argument("--collect", action="store_true",
                        help="write the summary from the cells' run directories, running nothing")
    parser.add_argument("--cell", type=int, help=argparse.SUPPRESS)  # one array task of --launcher slurm


def _summarise(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]], runs_dir: str,
               elsewhere: Collection[str] = ()) -> list[str]:
    """Writes and prints the summary (`elsewhere`: the cells another process runs); returns the names of the
    unfinished cells."""
    rows = summary_rows(sweep, cells, elsewhere)
    md, cs = write_summary(rows, Path(runs_dir) / sweep.name)
    print(md.read_text())
    print(f"summary: {md} and {cs}")
    return [row["run"] for row in rows if row["status"] != "finished"]


def _run_cell(cells: list[tuple[dict[str, Any], RunSpec]], index: int) -> int:
    """One array task: cell `index`, a SIGTERM passed on to its processes, SIGUSR1 requeueing the task."""
    if not 0 <= index < len(cells):
        raise ConfigError(f"--cell {index}: the sweep has cells 0 to {len(cells) - 1}")
    spec = cells[index][1]
    with forward_sigterm(), requeue_on_warning():
        execute(spec)
    print(f"done: {spec.name}")
    return 0


def _submit(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]], todo: list[int], args: argparse.Namespace,
            extra: list[str]) -> int:
    """The cells `todo` (grid indices) as one array job; with --wait, the summary once it has ended."""
    folder = Path(args.runs_dir) / sweep.name / "slurm"
    if todo:
        folder.mkdir(parents=True, exist_ok=True)
        cell_command = [sys.executable, "-m", "dvo.cli", "sweep", str(Path(args.sweep).resolve()),
                        "--runs-dir", args.runs_dir]
        script = folder / "sweep.sbatch"
        directives = {**sweep.slurm, **parse_directives(args.slurm)}
        write_text(script, batch_script(sweep.name, todo, folder.resolve() / "%A_%a.out", cell_command, extra,
                                        directives))
        job = submit(script, wait=args.wait)
        print(f"dvo sweep {sweep.name}: {len(todo)} of {len(cells)} cells submitted as array job {job} "
              f"(logs {folder}/{job}_<cell>.out)")
        if not args.wait:
            print(f"summary once they end: dvo sweep {args.sweep} --runs-dir {args.runs_dir} --collect")
            return 0
    if unfinished := _summarise(sweep, cells, args.runs_dir):
        raise ConfigError(f"{len(unfinished)} cells did not finish: {', '.join(unfinished)}")
    return 0


def run(args: argparse.Namespace) -> int:
    extra = args.fit_args
    sweep = Sweep.load(args.sweep)
    cells = sweep.cells(args.runs_dir, extra)
    if args.cell is not None:
        return _run_cell(cells, args.cell)
    if args.collect:
        if unfinished := _summarise(sweep, cells, args.runs_dir):
            print(f"{len(cells) - len(unfinished)} of {len(cells)} cells finished; not yet: {', '.join(unfinished)}")
            return 1
        return 0
    indices = [i for i, (_, spec) in enumerate(cells) if not is_finished(spec)]
    todo = [cells[i][1] for i in indices]
    check_options([spec for _, spec in cells] if args.dry_run else todo, Path(args.sweep))
    if args.dry_run:
        for _, spec in cells:
            print(" ".join(spec.command("fit")))
        return 0
    if args.launcher == "slurm":
        return _submit(sweep, cells, indices, args, extra)
    print(f"dvo sweep {sweep.name}: {len(cells)} cells, {len(cells) - len(todo)} finished, {len(todo)} to run")
    failures: list[str] = []
    elsewhere: list[str] = []
    jobs = max(1, args.jobs)

    def run(spec: RunSpec) -> None:
        try:
            execute(spec)
            print(f"  done: {spec.name}")
        except RunInUseError:
            elsewhere.append(spec.name)
            print(f"  skipped: {spec.name} (another process runs it)")
        except DvoError as err:
            failures.append(str(err))

    with forward_sigterm(), shared_cores(jobs) as threads, ThreadPoolExecutor(max_workers=jobs) as pool:
        if threads:
            print(f"  {jobs} cells at a time, {threads} thread(s) each")
        list(pool.map(run, todo))
    _summarise(sweep, cells, args.runs_dir, elsewhere)
    if elsewhere:
        print(f"{len(elsewhere)} cells run in another process, left to it: {', '.join(elsewhere)}; this command "
              "again (or --collect) once they end gives the whole summary")
    if failures:
        raise ConfigError("; ".join(failures))
    return 0
