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

Options the sweep does not know (`--trainer.max_steps 50`) go to every cell's `dvo fit`. Before any cell
starts, the `dvo fit` options of every cell to run are parsed as `dvo fit --print_config` would parse
them, so a mistyped option fails at once, naming it, instead of in every cell.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dvo.errors import ConfigError, DvoError, FormatError
from dvo.runner import RunSpec, check_options, execute, is_finished, read_results, read_run_file, shared_cores

SUMMARY_METRICS = ("t_rel", "r_rel", "rpe_trans", "rpe_rot", "ate")
SWEEP_KEYS = {"name": str, "configs": list, "grid": dict, "args": list, "labels": dict, "test": bool}


@dataclass
class Sweep:
    """A parsed sweep file (see the module docstring)."""

    name: str
    configs: list[str]
    grid: dict[str, list[Any]]
    args: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    test: bool = True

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
        )

    def label(self, key: str) -> str:
        return self.labels.get(key, key.rsplit(".", 1)[-1])

    def cells(self, runs_dir: str, extra_args: list[str]) -> list[tuple[dict[str, Any], RunSpec]]:
        """Every grid point with its run."""
        keys = list(self.grid)
        out = []
        for values in itertools.product(*(self.grid[k] for k in keys)):
            point = dict(zip(keys, values, strict=True))
            suffix = "-".join(f"{self.label(k)}{v}" for k, v in point.items())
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


def summary_rows(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]]) -> list[dict[str, Any]]:
    """One row per cell: its grid values and its test (else last validation) metrics."""
    rows = []
    for point, spec in cells:
        results = read_results(spec.run)
        if "test" in results:
            split, values = "test", results["test"]
        else:
            split, values = "val", results.get("fit", {}).get("val", {})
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
    md, cs = folder / "summary.md", folder / "summary.csv"

    def fmt(v: Any) -> str:
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r[c]) for c in columns) + " |" for r in rows]
    md.write_text("\n".join(lines) + "\n")
    with cs.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return md, cs


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="dvo sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep", help="sweep file, e.g. conf/sweeps/seq_len.yaml")
    parser.add_argument("--runs-dir", default="runs", help="folder of the run directories")
    parser.add_argument("--jobs", type=int, default=1, help="cells run in parallel (each gets cores // jobs threads)")
    parser.add_argument("--dry-run", action="store_true", help="print the cells' commands and exit")
    args, extra = parser.parse_known_args(argv)
    sweep = Sweep.load(args.sweep)
    cells = sweep.cells(args.runs_dir, extra)
    todo = [spec for _, spec in cells if not is_finished(spec)]
    check_options([spec for _, spec in cells] if args.dry_run else todo, Path(args.sweep))
    if args.dry_run:
        for _, spec in cells:
            print(" ".join(spec.command("fit")))
        return 0
    print(f"dvo sweep {sweep.name}: {len(cells)} cells, {len(cells) - len(todo)} finished, {len(todo)} to run")
    failures: list[str] = []
    jobs = max(1, args.jobs)

    def run(spec: RunSpec) -> None:
        try:
            execute(spec)
            print(f"  done: {spec.name}")
        except DvoError as err:
            failures.append(str(err))

    with shared_cores(jobs) as threads, ThreadPoolExecutor(max_workers=jobs) as pool:
        if threads:
            print(f"  {jobs} cells at a time, {threads} thread(s) each")
        list(pool.map(run, todo))
    md, cs = write_summary(summary_rows(sweep, cells), Path(args.runs_dir) / sweep.name)
    print(md.read_text())
    print(f"summary: {md} and {cs}")
    if failures:
        raise ConfigError("; ".join(failures))
    return 0
