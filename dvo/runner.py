"""Launching `dvo fit` / `dvo test` runs as subprocesses, for sweeps and hyperparameter search.

Each run is a separate process (a crash or a kill in one cell leaves the others alone) with a
deterministic name, so that launching it again resumes it from `runs/<name>/checkpoints/last.ckpt`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from dvo.errors import ConfigError, FormatError, RunInUseError
from dvo.lit.run import RunDir, RunResults
from dvo.yamlfile import read_mapping


@dataclass
class RunSpec:
    """One training run.

    Attributes:
        name: run name (`<runs_dir>/<name>/`).
        configs: config files, in order.
        overrides: dotted options and values (`{"data.init_args.seq_len": 7}`).
        args: further raw command-line arguments (`["--trainer.max_steps", "100"]`).
        runs_dir: folder of the run directories.
        group: wandb group.
        test: also run `dvo test` on the final checkpoint.
    """

    name: str
    configs: list[str]
    overrides: dict[str, Any] = field(default_factory=dict)
    args: list[str] = field(default_factory=list)
    runs_dir: str = "runs"
    group: str | None = None
    test: bool = True

    @property
    def run(self) -> RunDir:
        return RunDir(Path(self.runs_dir) / self.name)

    def command(self, subcommand: str) -> list[str]:
        """The command line of `dvo <subcommand>` (fit or test) of this run."""
        return [sys.executable, "-m", "dvo.cli", *self.arguments(subcommand)]

    def arguments(self, subcommand: str) -> list[str]:
        """The arguments of `dvo` for `subcommand`, starting with it."""
        cmd = [subcommand]
        for c in self.configs:
            cmd += ["--config", c]
        cmd += ["--name", self.name, "--runs_dir", self.runs_dir]
        if self.group:
            cmd += ["--group", self.group]
        for key, value in self.overrides.items():
            cmd += [f"--{key}", json.dumps(value) if not isinstance(value, str) else value]
        cmd += self.args
        if subcommand == "test":
            cmd += ["--ckpt_path", str(self.run.last_checkpoint)]
        return cmd


@contextmanager
def shared_cores(jobs: int) -> Iterator[str | None]:
    """Runs launched inside share the cores: `OMP_NUM_THREADS` = cores // `jobs` for their subprocesses
    (unless it is set already, or `jobs` is 1), restored afterwards. Yields the value set, or None."""
    if jobs <= 1 or "OMP_NUM_THREADS" in os.environ:
        yield None
        return
    os.environ["OMP_NUM_THREADS"] = threads = str(max(1, (os.cpu_count() or 1) // jobs))
    try:
        yield threads
    finally:
        del os.environ["OMP_NUM_THREADS"]


_TYPE_NAMES = {str: "a string", list: "a list", dict: "a mapping", bool: "true or false"}


def read_run_file(path: str | Path, kind: str, keys: dict[str, type], required: tuple[str, ...]) -> dict[str, Any]:
    """A sweep or search YAML file as a dict; `kind` names it in errors.

    Args:
        path: the file.
        kind: "sweep" or "search".
        keys: every key the file may have, with the type of its value.
        required: keys that must be present and non-empty.

    Raises:
        ConfigError: the file is missing.
        FormatError: it is not YAML, not a mapping, or a key is unknown, of another type, missing or empty.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: {kind} file not found")
    raw = {key: value for key, value in read_mapping(path).items() if value is not None}  # `key:` alone: not given
    if unknown := sorted(set(raw) - set(keys)):
        raise FormatError(path, f"unknown keys {unknown}; a {kind} file has {sorted(keys)}")
    for key, value in raw.items():
        if not isinstance(value, keys[key]):
            raise FormatError(path, f"`{key}` must be {_TYPE_NAMES[keys[key]]}, not {value!r}")
    for key in required:
        if not raw.get(key):
            raise FormatError(path, f"`{key}` is missing or empty")
    return raw


def is_finished(spec: RunSpec) -> bool:
    """The run's fit finished and, if the spec tests, its test too."""
    return RunResults.read(spec.run).finished(spec.test)


# The runs' processes now running (`execute`), to pass a SIGTERM on to (`forward_sigterm`), and whether one
# came: after it no run process starts (a stopped sweep launches no further cells).
_RUNNING: set[subprocess.Popen] = set()
_RUNNING_LOCK = threading.Lock()
_STOPPED = threading.Event()


def _call(command: list[str], out: IO[str]) -> int | None:
    """Run `command` to its end with output into `out`, its exit status; the process is in `_RUNNING`
    meanwhile. None, and nothing run, after a SIGTERM that `forward_sigterm` passed on."""
    with _RUNNING_LOCK:
        if _STOPPED.is_set():
            return None
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
        _RUNNING.add(proc)
    try:
        return proc.wait()
    finally:
        with _RUNNING_LOCK:
            _RUNNING.discard(proc)


@contextmanager
def handling(signum: int, handler: Callable[[int, Any], None]) -> Iterator[None]:
    """Inside, `handler` handles signal `signum`; the previous handler afterwards. Main thread only (Python
    installs handlers there; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signum, handler)
    try:
        yield
    finally:
        signal.signal(signum, previous)


@contextmanager
def forward_sigterm() -> Iterator[None]:
    """Inside, a SIGTERM to this process (a scheduler's requeue or preemption, `kill`) goes on to the runs'
    processes, which save at the end of their step and exit; this process waits for them instead of dying
    first, and starts no other run process (`execute` raises `ConfigError` for those)."""

    def forward(signum: int, frame: Any) -> None:
        with _RUNNING_LOCK:
            _STOPPED.set()
            for proc in _RUNNING:
                proc.send_signal(signum)

    _STOPPED.clear()
    with handling(signal.SIGTERM, forward):
        yield


def execute(spec: RunSpec) -> RunResults:
    """Run (or resume) `fit`, then `test`, each unless done already; output goes to `<run>/launch.log`. Returns
    the results.

    Raises:
        RunInUseError: another process holds the run (`dvo.lit.lock`): nothing was run.
        ConfigError: a subprocess failed; the message names the log file.
    """
    spec.run.root.mkdir(parents=True, exist_ok=True)
    log = spec.run.root / "launch.log"
    steps = ["fit", "test"] if spec.test else ["fit"]
    with log.open("a") as out:
        for sub in steps:  # each step read again: another process may have run it meanwhile (`dvo.lit.lock`)
            done = RunResults.read(spec.run)
            if done.fit_finished if sub == "fit" else done.finished(with_test=True):
                continue
            out.write(f"$ {' '.join(spec.command(sub))}\n")
            out.flush()
            code = _call(spec.command(sub), out)
            if code is None:
                out.write("not started: stopped by SIGTERM\n")
                raise ConfigError(f"run {spec.name}: `dvo {sub}` not started, stopped by SIGTERM; the same command "
                                  "again resumes")
            if code == RunInUseError.status:
                raise RunInUseError(f"run {spec.name}: in use by another process, left to it; see {log}")
            if code != 0:
                raise ConfigError(f"run {spec.name}: `dvo {sub}` exited with status {code}; see {log}")
    return RunResults.read(spec.run)


def check_options(specs: list[RunSpec], source: Path) -> None:
    """Parse each run's `dvo fit` options as its process would, running nothing: a mistyped option fails
    here, at once, instead of in every run.

    Raises:
        ConfigError: the options of a run do not parse; the message names `source`, the run and the option.
    """
    from dvo.lit.cli import options_error  # Lightning is imported only when runs are about to start

    for spec in specs:
        if error := options_error(spec.arguments("fit")):
            raise ConfigError(f"{source}: run {spec.name}: `dvo fit` refuses its options: {error}")
