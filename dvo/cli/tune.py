"""`dvo tune conf/tune/NAME.yaml`: hyperparameter search with Optuna.

    dvo tune FILE --trials N [--storage URL] [--heartbeat S] [--runs-dir runs] [--seed S] [-- DVO_FIT_ARGUMENTS...]

The search file's format, the study's storage and the workers' heartbeats: `dvo.tune`. Every worker (the same
command, by hand or under SLURM) runs trials until the study has `--trials` complete ones. Arguments after
`--` go to every trial's `dvo fit`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvo.errors import ConfigError
from dvo.runner import check_options
from dvo.tune import Search, complete_trials, open_study, shown_storage, trial_objective, work

FIT_ARGUMENTS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("search", help="search file, e.g. conf/tune/demo.yaml")
    parser.add_argument("--trials", type=int, required=True, help="complete trials wanted in the study")
    parser.add_argument("--storage", default=None,
                        help="SQLAlchemy URL of the study, e.g. postgresql://user@host/dvo (default: sqlite file)")
    parser.add_argument("--heartbeat", type=int, default=60,
                        help="seconds between a running trial's heartbeats; silent for twice that: retried")
    parser.add_argument("--runs-dir", default="runs", help="folder of the run directories")
    parser.add_argument("--seed", type=int, default=0, help="seed of the TPE sampler (plus the trial count)")


def run(args: argparse.Namespace) -> int:
    extra = args.fit_args
    if args.heartbeat < 1:
        raise ConfigError(f"--heartbeat must be at least 1 second, got {args.heartbeat}")
    search = Search.load(args.search)
    check_options([search.spec(f"{search.name}-t0", search.first_point(), extra, args.runs_dir)], Path(args.search))
    folder = Path(args.runs_dir) / search.name
    folder.mkdir(parents=True, exist_ok=True)
    storage = args.storage or f"sqlite:///{folder / 'study.db'}"
    study = open_study(search, storage, args.heartbeat)
    done = complete_trials(study)
    print(f"dvo tune {search.name}: {done} trials complete, running {max(0, args.trials - done)} more "
          f"({shown_storage(storage)})", flush=True)
    work(study, trial_objective(search, args.trials, extra, args.runs_dir), args.trials, args.heartbeat, args.seed)
    best = study.best_trial
    print(f"best trial {best.number}: {search.metric} = {best.value:.4f}, params {best.params}")
    return 0
