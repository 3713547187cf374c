"""Sweeps (`dvo sweep conf/sweeps/NAME.yaml`): a grid of runs, resumable, with a summary table.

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
finished cells and resumes interrupted ones from their `last.ckpt`; a cell that another process runs (the
same sweep launched twice, on one machine or several sharing the runs folder: `dvo.lit.lock`) is left to it,
so two launches share the cells out. With `--jobs N` the CPU cores are
shared out: each cell gets `cores // N` threads (`OMP_NUM_THREADS`, unless it is set already), so N
parallel cells do not oversubscribe the machine. The summary is written to
`<runs_dir>/<name>/summary.md` and `summary.csv`.

With `--launcher slurm` the unfinished cells become one SLURM array job (`dvo/slurm.py`; sbatch options
from the sweep file's `slurm:` mapping and `--slurm KEY=VALUE`), with the same run names, so submitting
again resumes; `--wait` returns when the job has ended and writes the summary, otherwise
`dvo sweep FILE --collect` writes it from the run directories (exit status 1 while cells are unfinished).

Arguments after `--` (`dvo sweep FILE -- --trainer.max_steps 50`) go to every cell's `dvo fit`. Before any
cell starts, the `dvo fit` options of every cell to run are parsed as `dvo fit --print_config` would parse
them, so a mistyped option fails at once, naming it, instead of in every cell. The command is
`dvo.cli.sweep`; this module reads sweep files and summarises their cells.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dvo import tables
from dvo.atomic import write_text
from dvo.errors import FormatError
from dvo.lit.run import RunResults
from dvo.runner import (
    RunSpec,
    is_finished,
    read_run_file,
)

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
        """The grid key's prefix in run names: its `labels` entry ("" for none), else its last dotted part."""
        return self.labels.get(key, _last_part(key))

    def column(self, key: str) -> str:
        """The grid key's column in the summary: its label, or its last dotted part where the label is ""."""
        return self.label(key) or _last_part(key)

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


def _last_part(key: str) -> str:
    """`model.init_args.network.init_args.mode` -> `mode`."""
    return key.rsplit(".", 1)[-1]


def _value_name(value: Any) -> str:
    """A grid value in a run name: lists joined by "x" (`[128, 192]` -> `128x192`), the rest as written."""
    return "x".join(map(_value_name, value)) if isinstance(value, list) else str(value)


def summary_rows(sweep: Sweep, cells: list[tuple[dict[str, Any], RunSpec]],
                 elsewhere: Collection[str] = ()) -> list[dict[str, Any]]:
    """One row per cell: its grid values, its status (`finished`; `running elsewhere` for the cells named in
    `elsewhere`, which another process held when this one reached them; else `incomplete`) and its test (else
    last validation) metrics."""
    rows = []
    for point, spec in cells:
        split, values = RunResults.read(spec.run).final()
        row: dict[str, Any] = {sweep.column(k): v for k, v in point.items()}
        row["run"] = spec.name
        row["status"] = ("finished" if is_finished(spec) else
                         "running elsewhere" if spec.name in elsewhere else "incomplete")
        for metric in SUMMARY_METRICS:
            row[metric] = values.get(f"{split}/{metric}", math.nan)
        rows.append(row)
    return rows


def write_summary(rows: list[dict[str, Any]], folder: Path) -> tuple[Path, Path]:
    """`summary.md` and `summary.csv` in `folder`; returns both paths."""
    columns = list(rows[0])
    md = write_text(folder / "summary.md", tables.markdown(columns, rows))
    return md, tables.write_csv(folder / "summary.csv", columns, rows)
