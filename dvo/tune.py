"""Hyperparameter search with Optuna (`dvo tune conf/tune/NAME.yaml`).

A search file:

```yaml
name: demo_lr                       # the study name and the prefix of every run name
configs: [conf/demo.yaml]
args: [--trainer.max_steps, "200"]
metric: val/t_rel                   # read from the run's results.json
direction: minimize
space:
  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}
  model.init_args.network.init_args.memory_rule: {type: categorical, choices: [or, and]}
```

The study lives in `--storage` (default `sqlite:///<runs_dir>/<name>/study.db`; any SQLAlchemy URL,
for example `postgresql://user@host/dvo`, a database shared by workers on several machines). Each trial
is a run named `<name>-t<number>`. Every worker (the same command, started by hand or by SLURM) runs
trials until the study has `--trials` complete ones; a trial does not start when the trials before it
already fill the count. A running trial writes a heartbeat every `--heartbeat` seconds; one whose
heartbeat stops for twice that (its worker killed, its node lost) is marked failed and retried with the
same parameters and run, which resumes from its `last.ckpt`. A trial whose run fails, or that is
interrupted with Ctrl-C, stays failed and is not counted.

Space entries: `float` and `int` take `low` <= `high` and `log` (then `low` > 0), `categorical` takes
`choices`. Arguments after `--` go to every trial's `dvo fit`; they are parsed once, with the space's first
point, before the study starts, so a mistyped option fails at once. The command is `dvo.cli.tune`; this
module reads search files and runs the study's workers.
"""

from __future__ import annotations

import math
import os
import re
import socket
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import optuna
import sqlalchemy
from optuna.trial import FrozenTrial, TrialState

from dvo.errors import ConfigError, FormatError
from dvo.runner import RunSpec, execute, read_run_file

# Keys of each kind of search-space entry besides `type`: (required, optional).
_ENTRY_KEYS = {"float": (("low", "high"), ("log",)), "int": (("low", "high"), ("log",)),
               "categorical": (("choices",), ())}
SEARCH_KEYS: dict[str, type] = {"name": str, "configs": list, "args": list, "metric": str, "direction": str,
                                "space": dict}


def _suggest(trial: optuna.Trial, key: str, spec: dict[str, Any]) -> Any:
    """The trial's value of the search-space entry `spec`."""
    if spec["type"] == "categorical":
        return trial.suggest_categorical(key, spec["choices"])
    suggest = trial.suggest_float if spec["type"] == "float" else trial.suggest_int
    return suggest(key, spec["low"], spec["high"], log=spec.get("log", False))


def _range_problem(spec: dict[str, Any]) -> str | None:
    """What is wrong with the values of a float or int range, or None."""
    number = int if spec["type"] == "int" else int | float
    low, high, log = spec["low"], spec["high"], spec.get("log", False)
    if not all(isinstance(v, number) and not isinstance(v, bool) for v in (low, high)):
        return f"low and high must be {'integers' if spec['type'] == 'int' else 'numbers'}, got {low!r} and {high!r}"
    if low > high:
        return f"low {low} is above high {high}"
    if not isinstance(log, bool):
        return f"log must be true or false, got {log!r}"
    if log and low <= 0:
        return f"a log range needs low > 0, got {low}"
    return None


def _entry_problem(spec: Any) -> str | None:
    """What is wrong with one search-space entry (`{type: float, low: 1e-5, high: 1e-3}`), or None."""
    if not isinstance(spec, dict):
        return f"must be a mapping with `type` and its keys, not {spec!r}"
    if spec.get("type") not in _ENTRY_KEYS:
        return f"type must be one of {sorted(_ENTRY_KEYS)}, got {spec.get('type')!r}"
    required, optional = _ENTRY_KEYS[spec["type"]]
    if missing := [k for k in required if k not in spec]:
        return f"missing {', '.join(f'`{k}`' for k in missing)} (a {spec['type']} entry has {list(required)})"
    if unknown := sorted(set(spec) - {"type", *required, *optional}):
        return f"unknown keys {unknown} (a {spec['type']} entry has {['type', *required, *optional]})"
    if spec["type"] == "categorical":
        choices = spec["choices"]
        return None if isinstance(choices, list) and choices else f"choices must be a non-empty list, not {choices!r}"
    return _range_problem(spec)


@dataclass
class Search:
    """A parsed search file (see the module docstring)."""

    name: str
    configs: list[str]
    space: dict[str, dict[str, Any]]
    metric: str = "val/t_rel"
    direction: Literal["minimize", "maximize"] = "minimize"
    args: list[str] = field(default_factory=list)

    @classmethod
    def load(cls, path: str | Path) -> Search:
        """Read and check a search file.

        Raises:
            ConfigError: the file is missing.
            FormatError: it is not YAML, or a key or a search-space entry is unknown, of another type or
                missing, or a range is empty.
        """
        path = Path(path)
        raw = read_run_file(path, "search", SEARCH_KEYS, ("configs", "space"))
        for key, spec in raw["space"].items():
            if problem := _entry_problem(spec):
                raise FormatError(path, f"space.{key}: {problem}")
        if raw.get("direction", "minimize") not in ("minimize", "maximize"):
            raise FormatError(path, f"direction must be minimize or maximize, not {raw['direction']!r}")
        return cls(
            name=raw.get("name", path.stem),
            configs=[str(c) for c in raw["configs"]],
            space=raw["space"],
            metric=raw.get("metric", "val/t_rel"),
            direction=raw.get("direction", "minimize"),
            args=[str(a) for a in raw.get("args", [])],
        )

    def spec(self, name: str, overrides: dict[str, Any], extra: list[str], runs_dir: str) -> RunSpec:
        """The run of one trial."""
        return RunSpec(name, self.configs, overrides, [*self.args, *extra], runs_dir, self.name, test=False)

    def first_point(self) -> dict[str, Any]:
        """A point of the space (each range's low end, each first choice), to check the runs' options."""
        return {key: spec["choices"][0] if spec["type"] == "categorical" else spec["low"]
                for key, spec in self.space.items()}


def _run_name(prefix: str, trial: FrozenTrial | optuna.Trial) -> str:
    return trial.user_attrs.get("run") or f"{prefix}-t{trial.number}"


def _retry_stale(study: optuna.Study, trial: FrozenTrial) -> None:
    """A trial whose heartbeat stopped (its worker was killed) is queued again, with its parameters and run."""
    study.enqueue_trial(trial.params, user_attrs={"retry_of": trial.number, "run": _run_name(study.study_name, trial)})


def counted_runs(study: optuna.Study) -> list[str]:
    """The runs that take up the study's `--trials`, oldest first: those whose latest trial is complete,
    running, waiting, or failed by a lost heartbeat (its retry being queued); not those pruned as surplus or
    failed by an error."""
    latest: dict[str, FrozenTrial] = {}
    for trial in study.get_trials(deepcopy=False):  # by number: a run is ranked by its first trial
        latest[_run_name(study.study_name, trial)] = trial
    return [run for run, trial in latest.items()
            if trial.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
            or (trial.state == TrialState.FAIL and "error" not in trial.user_attrs)]


def open_study(search: Search, storage: str, heartbeat: int) -> optuna.Study:
    """The study of `search` in the database at `storage` (created if new), with heartbeats.

    Raises:
        ConfigError: the URL is malformed, its database driver is not installed, or the database cannot be
            reached.
    """
    shown = shown_storage(storage)
    try:
        _check_port(storage, shown)
        with _quiet_experimental():
            rdb = optuna.storages.RDBStorage(storage, heartbeat_interval=heartbeat,
                                             heartbeat_stale_trial_callback=_retry_stale)
        return optuna.create_study(study_name=search.name, storage=rdb, direction=search.direction,
                                   load_if_exists=True)
    except ImportError as err:  # Optuna's, from the driver's ModuleNotFoundError
        driver = getattr(err.__cause__, "name", None) or "module"
        raise ConfigError(f"--storage {shown}: its database driver {driver} is not installed "
                          "(PostgreSQL: pip install 'dvo[cluster]')") from err
    except sqlalchemy.exc.ArgumentError as err:
        raise ConfigError(f"--storage {shown}: not a database URL ({err})") from err
    except (sqlalchemy.exc.OperationalError, optuna.exceptions.StorageInternalError) as err:
        reason = str(getattr(err, "orig", None) or err).strip().splitlines()[0]
        raise ConfigError(f"--storage {shown}: cannot open the study database: {reason}") from err


def _check_port(storage: str, shown: str) -> None:
    """Refuse a URL whose port sqlalchemy cannot read (a broken IPv6 host's included): its ValueError, whose text
    may hold a part of the password, becomes a ConfigError that names the URL as `shown`."""
    try:
        sqlalchemy.engine.make_url(storage)
    except ValueError:  # not its ArgumentError, which open_study words
        raise ConfigError(f"--storage {shown}: not a database URL: its port is not a number (the host and port "
                          "are HOST:PORT, an IPv6 host in brackets: [::1]:5432)") from None


# The password of a URL that sqlalchemy cannot read: `scheme://user:PASSWORD@`, up to the last @ before the path.
_PASSWORD = re.compile(r"(://[^:/@]*:)[^/]*@")


def shown_storage(storage: str) -> str:
    """The URL without its password, for messages (`***` in its place), even when it is not a valid URL."""
    try:
        return sqlalchemy.engine.make_url(storage).render_as_string(hide_password=True)
    except (sqlalchemy.exc.ArgumentError, ValueError):  # ValueError: a port that is not a number
        return _PASSWORD.sub(r"\1***@", storage)


@contextmanager
def _quiet_experimental() -> Iterator[None]:
    """Optuna's heartbeats and constant liar, without its warnings that they are experimental."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        yield


def _fail_stale(study: optuna.Study) -> None:
    with _quiet_experimental():
        optuna.storages.fail_stale_trials(study)


def complete_trials(study: optuna.Study) -> int:
    """The number of complete trials of the study."""
    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))


def trial_objective(search: Search, trials: int, extra: list[str], runs_dir: str
                    ) -> Callable[[optuna.Trial], float]:
    """A trial: pruned at once if the trials before it fill the count, else its run's metric."""

    def objective(trial: optuna.Trial) -> float:
        name = _run_name(search.name, trial)
        if name not in counted_runs(trial.study)[:trials]:
            raise optuna.TrialPruned(f"the trials before {name} fill the {trials} wanted")
        trial.set_user_attr("run", name)
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        overrides = {k: _suggest(trial, k, s) for k, s in search.space.items()}
        try:
            results = execute(search.spec(name, overrides, extra, runs_dir))
        except BaseException as err:  # a failed run or Ctrl-C: not retried (a killed worker is, by heartbeat)
            trial.set_user_attr("error", f"{type(err).__name__}: {err}")
            raise
        value = results.fit.get("val", {}).get(search.metric, math.nan)
        if not math.isfinite(value):
            trial.set_user_attr("error", f"no finite {search.metric}")
            raise ConfigError(f"run {name}: no finite {search.metric} in its results.json")
        return value

    return objective


def work(study: optuna.Study, objective: Callable[[optuna.Trial], float], trials: int, heartbeat: int,
         seed: int) -> None:
    """Run trials until the study has `trials` complete ones; wait while others run the last ones.

    Each trial's TPE sampler is seeded with `seed` plus the study's trial count: one worker repeats its
    study, and workers sharing one do not draw the same sequence of points."""
    while complete_trials(study) < trials:
        _fail_stale(study)
        if len(counted_runs(study)) < trials or study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            with _quiet_experimental():
                study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.get_trials(deepcopy=False)),
                                                           constant_liar=True)
            study.optimize(objective, n_trials=1, catch=())
        else:
            time.sleep(heartbeat)
