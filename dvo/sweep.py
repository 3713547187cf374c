"""`dvo sweep conf/sweeps/NAME.yaml`: a grid of runs, resumable, with a summary table.

A sweep file:

```yaml
name: seq_len                       # the wandb group and the prefix of every run name
configs: [conf/demo.yaml]           # config files of every cell
args: [--trainer.max_steps, "300"]  # fixed extra options
grid:                               # cartesian product of the values
  data.init_args.seq_len: [5, 7, 9, 11]
labels:                             # short names of grid keys in run names and tables
  data.init_args.seq_len: T
test: true                          # run `dvo test` after each fit
```

Cells are separate processes named `<name>-<label><value>...`; launching the sweep again skips
finished cells and resumes interrupted ones from their `last.ckpt`. With `--jobs N` the CPU cores are
shared out: each cell gets `cores // N` threads (`OMP_NUM_THREADS`, unless it is set already), so N
parallel cells do not oversubscribe the machine. The summary is written to
`<runs_dir>/<name>/summary.md` and `summary.csv`.

With `--launcher slurm` the unfinished cells become one SLURM array job (`dvo/slurm.py`; sbatch options
from the sweep file's `slurm:` mapping and `--slurm KEY=VALUE`), with the same run names, so submitting
again resumes; `--wait` returns when the job has ended and writes the summary, otherwise
`dvo sweep FILE --collect` writes it from the run directories (exit status 1 while cells are unfinished).

Options the sweep does not know (`--trainer.max_steps 50`) go to every cell's `dvo fit`. Before any cell
starts, the `dvo fit` options of every cell to run are parsed as `dvo fit --print_config` would parse
them, so a mistyped option fails at once, naming it, instead of in every cell.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dvo import tables
from dvo.errors import ConfigError, DvoError, FormatError
from dvo.lit.run import RunResults
from dvo.runner import (
    RunSpec,
    check_options,
    execute,
    forward_sigterm,
    is_finished,
    read_run_file,
    shared_cores,
)
from dvo.slurm import batch_script, parse_directives, requeue_on_warning, submit

SUMMARY_METRICS = ("t_rel", "r_rel", "rpe_trans", "rpe_rot", "ate")
SWEEP_KEYS = {"name": str, "configs": list, "grid": dict, "args": list, "labels": dict, "test": bool,
              "slurm": dict}


@dataclass
class Sweep:
    """A parsed sweep file (see the module docstring)."""

    name: str
    configs: list[str]
    grid: dict[str, list[Any]]
    args: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    test: bool = True
    slurm: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path) -> Sweep:
        """Read and check a sweep file.

        Raises:
            ConfigError: the file is missing.
            FormatError: it is not YAML, or a key is unknown, of another type, missing or empty.
        """
        path = Path(path)
        raw = read_run_file(path, "sweep", SWEEP_KEYS, ("configs", "grid"))
        if bad := [k for k, v in raw["grid"].items() if not isinstance(v, list) or not v]:
            raise FormatError(path, f"grid values must be non-empty lists, not for {bad}")
        return cls(
            name=raw.get("name", path.stem),
            configs=[str(c) for c in raw["configs"]],
            grid=raw["grid"],
            args=[str(a) for a in raw.get("args", [])],
            labels=raw.get("labels", {}),
            test=raw.get("test", True),
            slurm=raw.get("slurm", {}),
        )

    def label(self, key: str) -> str:
        return self.labels.get(key, key.rsplit(".", 1)[-1])

    def cells(self, runs_dir: str, extra_args: list[str]) -> list[tuple[dict[str, Any], RunSpec]]:
        """Every grid point with its run."""
        keys = list(self.grid)
        out = []
        for values in itertools.product(*(self.grid[k] for k in keys)):
            point = dict(zip(keys, values, strict=True))
            suffix = "-".join(f"{self.label(k)}{_value_name(v)}" for k, v in point.items())
            spec = RunSpec(
                name=f"{self.name}-{suffix}",
                configs=self.configs,
                overrides=point,
                args=[*self.args, *extra_args],
                runs_dir=runs_dir,
                group=self.name,
                test=self.test,
            )
            out.append((point, spec))
        return out


def _value_name(value: Any) -> str:
    """A grid value in a run name: lists joined by "x" (`[128, 192]` -> `128x192`), the rest as written."""
    return "x".join(map(_value_name, value)) if isinstance(value, list) else str(value)


def summary_rows(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]]) -> list[dict[str, Any]]:
    """One row per cell: its grid values and its test (else last validation) metrics."""
    rows = []
    for point, spec in cells:
        split, values = RunResults.read(spec.run).final()
        row: dict[str, Any] = {sweep.label(k): v for k, v in point.items()}
        row["run"] = spec.name
        row["status"] = "finished" if is_finished(spec) else "incomplete"
        for metric in SUMMARY_METRICS:
            row[metric] = values.get(f"{split}/{metric}", math.nan)
        rows.append(row)
    return rows


def write_summary(rows: list[dict[str, Any]], folder: Path) -> tuple[Path, Path]:
    """`summary.md` and `summary.csv` in `folder`; returns both paths."""
    folder.mkdir(parents=True, exist_ok=True)
    columns = list(rows[0])
    md = folder / "summary.md"
    md.write_text(tables.markdown(columns, rows))
    return md, tables.write_csv(folder / "summary.csv", columns, rows)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dvo sweep", description=__doc__.split("\n\n")[0])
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
    return parser


def _summarise(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]], runs_dir: str) -> list[str]:
    """Writes and prints the summary; returns the names of the unfinished cells."""
    rows = summary_rows(sweep, cells)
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
                        "--runs-dir", args.runs_dir, *extra]
        script = folder / "sweep.sbatch"
        directives = {**sweep.slurm, **parse_directives(args.slurm)}
        script.write_text(batch_script(sweep.name, todo, folder.resolve() / "%A_%a.out", cell_command, directives))
        job = submit(script, wait=args.wait)
        print(f"dvo sweep {sweep.name}: {len(todo)} of {len(cells)} cells submitted as array job {job} "
              f"(logs {folder}/{job}_<cell>.out)")
        if not args.wait:
            print(f"summary once they end: dvo sweep {args.sweep} --runs-dir {args.runs_dir} --collect")
            return 0
    if unfinished := _summarise(sweep, cells, args.runs_dir):
        raise ConfigError(f"{len(unfinished)} cells did not finish: {', '.join(unfinished)}")
    return 0


def main(argv: list[str]) -> int:
    args, extra = _parser().parse_known_args(argv)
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
    jobs = max(1, args.jobs)

    def run(spec: RunSpec) -> None:
        try:
            execute(spec)
            print(f"  done: {spec.name}")
        except DvoError as err:
            failures.append(str(err))

    with forward_sigterm(), shared_cores(jobs) as threads, ThreadPoolExecutor(max_workers=jobs) as pool:
        if threads:
            print(f"  {jobs} cells at a time, {threads} thread(s) each")
        list(pool.map(run, todo))
    _summarise(sweep, cells, args.runs_dir)
    if failures:
        raise ConfigError("; ".join(failures))
    return 0
