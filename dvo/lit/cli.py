"""`dvo fit | validate | test | predict`: the LightningCLI application.

On top of LightningCLI this adds the run directory (`runs/<name>/`, see `dvo.lit.run`): loggers
(CSV always, wandb offline unless `--wandb false` or `WANDB_MODE=disabled`), checkpoints (`last.ckpt`
every `--save_every_n_steps` steps and at the end, `best.ckpt` by validation t_rel), atomic saves,
and automatic resume: relaunching the same command continues from `runs/<name>/checkpoints/last.ckpt`
with the same wandb run id and step counter. The checkpoint a command starts from is checked before
anything is written (`dvo.lit.resume`): readable, options that agree with it, steps left to train. One process
at a time writes a run directory (`dvo.lit.lock`): a second one on the same run exits with `RunInUseError.status`.
"""

from __future__ import annotations

import io
import os
import sys
from contextlib import ExitStack, redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

from jsonargparse import ArgumentError, Namespace
from jsonargparse.typing import NonNegativeInt
from lightning.pytorch import Trainer
from lightning.pytorch.callbacks import Callback, ModelCheckpoint, ModelSummary, ProgressBar
from lightning.pytorch.cli import LightningArgumentParser, LightningCLI, SaveConfigCallback
from lightning.pytorch.loggers import CSVLogger, Logger, WandbLogger
from lightning.pytorch.utilities.exceptions import MisconfigurationException, SIGTERMException

from dvo.atomic import replacing
from dvo.checkpoint import CheckpointError
from dvo.errors import ConfigError, DataError, DvoError, dvo_cause
from dvo.lit.callbacks import LastCheckpoint, ParameterSummary, ResultsCallback, StepProgressBar
from dvo.lit.checkpoint_io import AtomicCheckpointIO
from dvo.lit.lock import launches_run, run_lock
from dvo.lit.options import check_config_files, check_values, usage_error
from dvo.lit.precise_bn import PreciseBatchNorm
from dvo.lit.presets import PARSER_MODE
from dvo.lit.resume import DATA_CONFIG_KEY, check_start, plain
from dvo.lit.run import RunDir, run_name
from dvo.lit.splits import keep_needed
from dvo.quiet import quiet


def values(cfg: Namespace) -> dict[str, Any]:
    """The option values of a parsed configuration, without jsonargparse's records of the files they came from
    (a preset's parts, `trainer: trainer/paper.yaml`, leave a `__path__` in each group): run names, the resume
    check and the data options of checkpoints depend on the values only."""
    return cfg.clone(with_meta=False).as_dict()


class RunConfigCallback(SaveConfigCallback):
    """Writes the resolved configuration to `runs/<name>/config.yaml` (rank 0, before fit/test), and the data
    options into every checkpoint (`dvo.lit.resume.DATA_CONFIG_KEY`), so a resume can check them."""

    def setup(self, trainer: Trainer, pl_module: Any, stage: str) -> None:
        if trainer.is_global_zero:
            with replacing(Path(trainer.default_root_dir) / self.config_filename) as path:
                self.parser.save(self.config, path, skip_unset=False, overwrite=True, multifile=False)

    def on_save_checkpoint(self, trainer: Trainer, pl_module: Any, checkpoint: dict[str, Any]) -> None:
        checkpoint[DATA_CONFIG_KEY] = plain(values(self.config).get("data"))


class DvoCLI(LightningCLI):
    """LightningCLI with run directories, default loggers and checkpoints, and auto-resume.

    Args:
        held: where the run directory's lock is held (`dvo.lit.lock`), released when the caller closes it.
    """

    def __init__(self, *args: Any, held: ExitStack, **kwargs: Any) -> None:
        self.held = held
        super().__init__(*args, **kwargs)

    def add_arguments_to_parser(self, parser: LightningArgumentParser) -> None:
        parser.add_argument("--name", type=str | None, default=None, help="Run name (default: <config>-<hash>)")
        parser.add_argument("--runs_dir", type=str, default="runs", help="Folder holding the run directories")
        parser.add_argument("--group", type=str | None, default=None, help="wandb group (sweeps set it)")
        parser.add_argument("--wandb", type=bool, default=True, help="Log to wandb (offline unless WANDB_MODE)")
        parser.add_argument("--save_every_n_steps", type=int, default=200, help="last.ckpt interval in steps")
        parser.add_argument("--monitor", type=str, default="val/t_rel", help="metric of best.ckpt (lower is better)")
        parser.add_argument("--precise_bn_batches", type=NonNegativeInt, default=0,
                            help="fit: recompute the BatchNorm statistics of the final last.ckpt over this many "
                                 "training batches, flip-balanced (dvo.lit.precise_bn; 0: keep the running ones)")

    def init_parser(self, **kwargs: Any) -> LightningArgumentParser:
        """LightningCLI's parser (of each subcommand too), raising its errors instead of printing a page of usage."""
        return super().init_parser(**{**kwargs, "exit_on_error": False})

    def parse_arguments(self, parser: LightningArgumentParser, args: Any) -> None:
        """Parse (the `--config` files' YAML first: `dvo.lit.options`), find the run directory, resolve
        `--ckpt_path last`, and check the checkpoint given before LightningCLI reads its hyper-parameters
        (`dvo.lit.resume`).

        Raises:
            UsageError: the options do not parse (one line).
            FormatError: a `--config` file is not YAML.
        """
        check_config_files([str(arg) for arg in args or []])
        try:
            super().parse_arguments(parser, args)
        except ArgumentError as err:
            raise dvo_cause(err) or usage_error(err) from None
        subcommand = self.config["subcommand"]
        cfg = self.config[subcommand]
        files = [str(p) for p in (cfg.get("config") or [])]
        self.run = RunDir(Path(cfg.runs_dir) / (cfg.name or run_name(values(cfg), files)))
        if cfg.get("ckpt_path") == "last":
            if not self.run.last_checkpoint.is_file():
                raise DataError(f"--ckpt_path last: {self.run.last_checkpoint} does not exist")
            cfg.ckpt_path = str(self.run.last_checkpoint)
        if cfg.get("ckpt_path"):
            self._check_start(Path(cfg.ckpt_path), explicit=True)

    def before_instantiate_classes(self) -> None:
        cfg = self.config[self.subcommand]
        check_values(cfg)
        if self.subcommand == "fit" and cfg.get("ckpt_path") is None and (latest := self.run.resume_checkpoint()):
            try:
                self._check_start(latest, explicit=False)
            except CheckpointError as err:
                raise CheckpointError(f"{err}; run {self.run.name} cannot resume from it. {self._fallback(latest)}") \
                    from err
            cfg.ckpt_path = str(latest)
            print(f"dvo: resuming {self.run.name} from {latest}", file=sys.stderr)

    def _check_start(self, path: Path, explicit: bool) -> None:
        """`dvo.lit.resume.check_start` with this command's options: `dvo fit` compares the model and data
        options, and needs steps left to train from a checkpoint given explicitly; the others compare the model's."""
        subcommand = self.config["subcommand"]
        cfg = self.config[subcommand]
        fit = subcommand == "fit"
        check_start(path, values(cfg), ("model", "data") if fit else ("model",),
                    cfg.trainer.max_steps if fit and explicit else None)

    def _fallback(self, broken: Path) -> str:
        """What to do when the run's latest checkpoint `broken` is unreadable (it is left as it is)."""
        advice = f"It is left as it is: move it away (e.g. to {broken.name}.broken), then "
        if others := [p for p in self.run.checkpoint_files() if p != broken]:
            return advice + f"resume from another checkpoint of the run: --ckpt_path {others[0]}"
        return advice + "relaunch to train the run from the start"

    def instantiate_trainer(self, **kwargs: Any) -> Trainer:
        """The Trainer of the parsed options, with the run directory's loggers, checkpoints and results; from
        here on the run directory is written, so it is held first (`dvo.lit.lock`: options, checkpoints and data
        that fail their checks leave nothing behind)."""
        if launches_run():
            self.held.enter_context(run_lock(self.run.root, self.config["subcommand"]))
        trainer = self.config_init[self.subcommand]["trainer"]  # the parsed options, classes instantiated
        cfg = self.config[self.subcommand]
        keep_needed(self.datamodule, self.config["subcommand"], bool(cfg.get("ckpt_path")))
        given = trainer.get("callbacks") or []
        callbacks = [*(given if isinstance(given, list) else [given]),
                     *self._checkpoints(cfg.save_every_n_steps, cfg.precise_bn_batches)]
        if trainer.get("enable_progress_bar") is not False and not any(isinstance(c, ProgressBar) for c in callbacks):
            callbacks.append(StepProgressBar())
        if trainer.get("enable_model_summary") is not False and not any(isinstance(c, ModelSummary) for c in callbacks):
            callbacks.append(ParameterSummary())
        logger = trainer.get("logger")
        plugins = trainer.get("plugins") or []
        return super().instantiate_trainer(
            default_root_dir=str(self.run.root),
            use_distributed_sampler=False,  # dvo's loaders shard and resume their own sampling (dvo.data.resumable)
            logger=self._loggers(cfg) if logger in (None, True) else logger,
            plugins=[*plugins, AtomicCheckpointIO()] if isinstance(plugins, list) else plugins,
            callbacks=callbacks,
            **kwargs,
        )

    def _loggers(self, cfg: Namespace) -> list[Logger]:
        # One CSV folder per launch (csv/version_N/metrics.csv): CSVLogger rewrites an existing file.
        loggers: list[Logger] = [CSVLogger(save_dir=str(self.run.root), name="csv")]
        if cfg.wandb and os.environ.get("WANDB_MODE", "offline") != "disabled":
            import wandb  # only for runs that log to it

            os.environ.setdefault("WANDB_MODE", "offline")
            self.held.push(_end_wandb_run)
            loggers.append(
                QuietWandbLogger(
                    name=self.run.name,
                    id=self.run.wandb_id(),
                    save_dir=str(self.run.root),
                    project="dvo",
                    group=cfg.group,
                    resume="allow",
                    offline=os.environ["WANDB_MODE"] == "offline",
                    settings=wandb.Settings(quiet=True),
                )
            )
        return loggers

    def _checkpoints(self, every_n_steps: int, precise_bn_batches: int) -> list[Callback]:
        best = ModelCheckpoint(
            dirpath=self.run.checkpoints,
            filename="best",
            monitor=self.config[self.subcommand].monitor,
            mode="min",
            save_top_k=1,
            enable_version_counter=False,
        )
        precise = [PreciseBatchNorm(str(self.run.last_checkpoint), precise_bn_batches)] if precise_bn_batches else []
        return [*precise, LastCheckpoint(self.run.last_checkpoint, every_n_steps), best, ResultsCallback()]


class QuietWandbLogger(WandbLogger):
    """Lightning's wandb logger without the `anonymous=None` it passes to `wandb.init` whatever it is given, which
    recent wandb versions answer with "The anonymous setting has no effect" on every run. dvo's runs also pass
    `wandb.Settings(quiet=True)`: no version banner, no 30-line history and summary at the end of each run."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._wandb_init.pop("anonymous", None)


def _end_wandb_run(exc_type: type[BaseException] | None, *_: object) -> None:
    """Ends the wandb run a command logged to, when the command returns (an `ExitStack` exit callback): a
    later command in the same process (the demo's stages) starts its own run instead of reusing this one."""
    wandb = sys.modules.get("wandb")
    if wandb is not None and wandb.run is not None:
        wandb.finish(exit_code=0 if exc_type is None else 1)


# The exit status of a run stopped by SIGTERM (saved, resumable): the shell's status of a command killed by it.
TERMINATED_STATUS = 128 + 15


# how the Lightning subcommands build their DvoCLI (also benchmarks/bench_train.py's trainer)
CLI_OPTIONS: dict[str, Any] = {
    "model_class": None,
    "datamodule_class": None,
    "subclass_mode_model": True,
    "subclass_mode_data": True,
    "save_config_callback": RunConfigCallback,
    "save_config_kwargs": {"overwrite": True},
    "auto_configure_optimizers": False,
    "parser_kwargs": {"parser_mode": PARSER_MODE},  # presets composed by override (dvo.lit.presets)
}


def lightning_main(argv: list[str]) -> int:
    """Entry point of the Lightning subcommands; `argv` starts with the subcommand."""
    try:
        with ExitStack() as held, quiet():  # Lightning's notes on dvo's choices, this call only
            DvoCLI(**CLI_OPTIONS, args=argv, held=held)
    except SIGTERMException:
        print("dvo: stopped by SIGTERM; the same command resumes from the run's last.ckpt", file=sys.stderr)
        return TERMINATED_STATUS
    except MisconfigurationException as err:  # what Lightning refuses that `check_values` does not know
        raise ConfigError(" ".join(str(err).split())) from err
    return 0


def options_error(argv: list[str]) -> str | None:
    """What `dvo <argv>` (a Lightning subcommand and its options) refuses in its options, on one line; None
    when they parse. Nothing runs: the options are parsed with `--print_config`, whose output is dropped."""
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        try:
            lightning_main([*argv, "--print_config"])
        except SystemExit:  # --print_config's exit, once the options parse
            return None
        except DvoError as err:
            return str(err)
    return None
