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
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import optuna

from dvo.errors import ConfigError
from dvo.runner import RunSpec, execute, read_run_file

_SUGGEST = {
    "float": lambda t, k, s: t.suggest_float(k, s["low"], s["high"], log=s.get("log", False)),
    "int": lambda t, k, s: t.suggest_int(k, s["low"], s["high"], log=s.get("log", False)),
    "categorical": lambda t, k, s: t.suggest_categorical(k, s["choices"]),
}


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
        path = Path(path)
        raw = read_run_file(path, "search", ("configs", "space"))
        for key, spec in raw["space"].items():
            if spec.get("type") not in _SUGGEST:
                kind = spec.get("type")
                raise ConfigError(f"{path}: space.{key}.type must be one of {sorted(_SUGGEST)}, got {kind!r}")
        if raw.get("direction", "minimize") not in ("minimize", "maximize"):
            raise ConfigError(f"{path}: direction must be minimize or maximize")
        return cls(
            name=raw.get("name", path.stem),
            configs=[str(c) for c in raw["configs"]],
            space=raw["space"],
            metric=raw.get("metric", "val/t_rel"),
            direction=raw.get("direction", "minimize"),
            args=[str(a) for a in raw.get("args", [])],
        )


def _retry_interrupted(study: optuna.Study) -> None:
    """Trials left RUNNING by a killed process fail, and their parameters are queued again."""
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study._storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.FAIL)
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
        overrides = {k: _SUGGEST[s["type"]](trial, k, s) for k, s in search.space.items()}
        name = trial.user_attrs.get("run") or f"{search.name}-t{trial.number}"
        trial.set_user_attr("run", name)
        spec = RunSpec(name, search.configs, overrides, [*search.args, *extra], args.runs_dir, search.name, test=False)
        value = execute(spec).get("fit", {}).get("val", {}).get(search.metric, math.nan)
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
