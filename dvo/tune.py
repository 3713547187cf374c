"""`dvo tune conf/tune/NAME.yaml`: hyperparameter search with Optuna.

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
for example a PostgreSQL database shared by several machines). Each trial is a run named
`<name>-t<number>`. Running the command again continues the study until `--trials` trials are
complete; a trial interrupted by a crash is retried with the same parameters and resumes its run.

Space entries: `float` and `int` take `low` <= `high` and `log` (then `low` > 0), `categorical` takes
`choices`. Options the command does not know go to every trial's `dvo fit`; they are parsed once, with
the space's first point, before the study starts, so a mistyped option fails at once.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import optuna

from dvo.errors import ConfigError, FormatError
from dvo.runner import RunSpec, check_options, execute, read_run_file

# Keys of each kind of search-space entry besides `type`: (required, optional).
_ENTRY_KEYS = {"float": (("low", "high"), ("log",)), "int": (("low", "high"), ("log",)),
               "categorical": (("choices",), ())}
SEARCH_KEYS = {"name": str, "configs": list, "args": list, "metric": str, "direction": str, "space": dict}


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
    direction: str = "minimize"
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


def _retry_interrupted(study: optuna.Study) -> None:
    """Trials left RUNNING by a killed process fail, and their parameters are queued again."""
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
        study.enqueue_trial(trial.params, user_attrs={"retry_of": trial.number, "run": trial.user_attrs.get("run")})


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="dvo tune", description=__doc__.split("\n\n")[0])
    parser.add_argument("search", help="search file, e.g. conf/tune/demo.yaml")
    parser.add_argument("--trials", type=int, required=True, help="complete trials wanted in the study")
    parser.add_argument("--storage", default=None, help="SQLAlchemy URL of the study (default: sqlite file)")
    parser.add_argument("--runs-dir", default="runs", help="folder of the run directories")
    parser.add_argument("--seed", type=int, default=0, help="seed of the TPE sampler")
    args, extra = parser.parse_known_args(argv)
    search = Search.load(args.search)
    check_options([search.spec(f"{search.name}-t0", search.first_point(), extra, args.runs_dir)], Path(args.search))
    folder = Path(args.runs_dir) / search.name
    folder.mkdir(parents=True, exist_ok=True)
    storage = args.storage or f"sqlite:///{folder / 'study.db'}"
    study = optuna.create_study(
        study_name=search.name,
        storage=storage,
        direction=search.direction,
        sampler=optuna.samplers.TPESampler(seed=args.seed),
        load_if_exists=True,
    )
    _retry_interrupted(study)

    def objective(trial: optuna.Trial) -> float:
        overrides = {k: _suggest(trial, k, s) for k, s in search.space.items()}
        name = trial.user_attrs.get("run") or f"{search.name}-t{trial.number}"
        trial.set_user_attr("run", name)
        results = execute(search.spec(name, overrides, extra, args.runs_dir))
        value = results.get("fit", {}).get("val", {}).get(search.metric, math.nan)
        if not math.isfinite(value):
            raise ConfigError(f"run {name}: no finite {search.metric} in its results.json")
        return value

    done = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
    remaining = max(0, args.trials - done)
    print(f"dvo tune {search.name}: {done} trials complete, running {remaining} more ({storage})")
    study.optimize(objective, n_trials=remaining, catch=())
    best = study.best_trial
    print(f"best trial {best.number}: {search.metric} = {best.value:.4f}, params {best.params}")
    return 0
