"""Run directories: deterministic names, so that a relaunched command finds its own run.

`runs/<name>/` holds `config.yaml`, `checkpoints/` (`last.ckpt`, `best.ckpt`), `csv/version_N/` (CSV
logs, one folder per launch),
`wandb/` (offline wandb files), `wandb_id` and `results.json`.
"""

from __future__ import annotations

import hashlib
import json
import secrets
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dvo.atomic import write_text

# Options that do not change what is trained, so they do not change the run's name.
_NAME_INDEPENDENT = ("name", "runs_dir", "group", "ckpt_path", "config", "print_config", "wandb")


@dataclass(frozen=True)
class RunDir:
    """The folder of one run."""

    root: Path

    @property
    def name(self) -> str:
        return self.root.name

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def last_checkpoint(self) -> Path:
        return self.checkpoints / "last.ckpt"

    def resume_checkpoint(self) -> Path | None:
        """The checkpoint a relaunch resumes from: `last.ckpt`, else the newest `hpc_ckpt_N.ckpt`.

        `last.ckpt` is written at a step boundary (every `save_every_n_steps`, at the end, on Ctrl+C and
        SIGTERM), so the resumed run equals an uninterrupted one. Lightning writes `hpc_ckpt_N.ckpt` inside its
        SIGUSR1 handler (SLURM's time-limit warning), wherever in a step the signal lands, so it may hold the
        weights of one step with the counters of the one before: it is only the fallback of a run killed
        before its first `last.ckpt`."""
        if self.last_checkpoint.is_file():
            return self.last_checkpoint
        return max(self.root.glob("hpc_ckpt_*.ckpt"), key=lambda p: p.stat().st_mtime, default=None)

    def checkpoint_files(self) -> list[Path]:
        """Every checkpoint of the run: `checkpoints/*.ckpt` (`last`, `best`) and the `hpc_ckpt_N.ckpt` files."""
        return [*sorted(self.checkpoints.glob("*.ckpt")), *sorted(self.root.glob("hpc_ckpt_*.ckpt"))]

    @property
    def results(self) -> Path:
        return self.root / "results.json"

    def wandb_id(self) -> str:
        """The run's wandb id, created once and kept in `wandb_id` so a resumed run continues it."""
        path = self.root / "wandb_id"
        if path.is_file():
            return path.read_text().strip()
        run_id = secrets.token_hex(4)
        write_text(path, run_id + "\n")
        return run_id


def config_digest(config: dict[str, Any]) -> str:
    """Eight hex digits of a hash of the configuration, ignoring options listed in `_NAME_INDEPENDENT`."""
    kept = {k: v for k, v in config.items() if k not in _NAME_INDEPENDENT}
    blob = json.dumps(kept, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:8]


def run_name(config: dict[str, Any], config_files: list[str]) -> str:
    """`<stem of the last config file>-<digest>`, or `run-<digest>` without config files."""
    stem = Path(config_files[-1]).stem if config_files else "run"
    return f"{stem}-{config_digest(config)}"


@dataclass(frozen=True)
class RunResults:
    """A run's `results.json` (written by `ResultsCallback`), read once: `fit` (status, global step, last
    validation values, ...), `test` and `validate` values, each {} when absent."""

    raw: dict[str, Any]

    @classmethod
    def read(cls, run: RunDir) -> RunResults:
        """The run's results; empty when it has no `results.json` yet."""
        return cls(json.loads(run.results.read_text()) if run.results.is_file() else {})

    @property
    def fit(self) -> dict[str, Any]:
        return self.raw.get("fit", {})

    @property
    def test(self) -> dict[str, Any]:
        return self.raw.get("test", {})

    @property
    def has_test(self) -> bool:
        return "test" in self.raw

    @property
    def fit_finished(self) -> bool:
        return self.fit.get("status") == "finished"

    def finished(self, with_test: bool) -> bool:
        """`fit` finished and, if `with_test`, tested."""
        return self.fit_finished and (not with_test or self.has_test)

    def final(self) -> tuple[str, dict[str, Any]]:
        """("test", the test values) when the run was tested, else ("val", the last validation's)."""
        return ("test", self.test) if self.has_test else ("val", self.fit.get("val", {}))
