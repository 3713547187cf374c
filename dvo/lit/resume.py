"""The checkpoint a `dvo` Lightning command starts from, checked before anything is written.

A checkpoint given as `--ckpt_path` (or a run's `last.ckpt` picked up to resume) must be a readable `dvo fit`
checkpoint (`dvo.checkpoint.load_run_checkpoint`), and the options of the command must agree with the
checkpoint's: LightningCLI would otherwise replace the model options given with the checkpoint's
hyper-parameters without a word (`--model...width 0.25` trained at the checkpoint's 0.125), and a resumed
run would train on other data. The model options are the checkpoint's `hyper_parameters`; the data options
are what `DATA_CONFIG_KEY` records (`dvo.lit.cli.RunConfigCallback` writes it into every checkpoint).
Options that do not change what is trained or evaluated are not compared (`INDEPENDENT_KEYS`). A `dvo fit`
from a checkpoint already at `trainer.max_steps` is refused instead of training 0 steps.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from dvo.checkpoint import load_run_checkpoint
from dvo.errors import ConfigError

DATA_CONFIG_KEY = "dvo_data_config"  # the data options of the run, in its checkpoints
# The files the weights started from (a checkpoint's weights replace them), where and how fast data loads, and
# how the network is run (compiled, memory format): a resumed run may change them.
INDEPENDENT_KEYS = ("init_from", "encoder_weights", "num_workers", "cache_dir", "compile_encoder", "channels_last")


def plain(value: Any) -> Any:
    """An option value as JSON types (tuples become lists, paths strings), as stored in a checkpoint."""
    return json.loads(json.dumps(value, default=str))


def saved_options(checkpoint: dict[str, Any]) -> dict[str, Any]:
    """The `model` (and, when recorded, `data`) options of a Lightning checkpoint, as `{class_path, init_args}`."""
    hparams = {k: v for k, v in checkpoint.get("hyper_parameters", {}).items() if k != "_instantiator"}
    model = {"init_args": {k: v for k, v in hparams.items() if k != "_class_path"}}
    if "_class_path" in hparams:
        model["class_path"] = hparams["_class_path"]
    options = {"model": model}
    if DATA_CONFIG_KEY in checkpoint:
        options["data"] = checkpoint[DATA_CONFIG_KEY]
    return options


def conflicts(given: Any, saved: Any, prefix: str) -> list[tuple[str, Any, Any]]:
    """(dotted key, given value, saved value) of every option both have with different values.

    Keys only one side has (an option newer or older than the checkpoint) and `INDEPENDENT_KEYS` are skipped.
    """
    if not (isinstance(given, dict) and isinstance(saved, dict)):
        return [] if given == saved else [(prefix, given, saved)]
    found = []
    for key in given:
        if key in saved and key not in INDEPENDENT_KEYS:
            found += conflicts(given[key], saved[key], f"{prefix}.{key}")
    return found


def check_start(path: Path, given: dict[str, Any], sections: tuple[str, ...], max_steps: int | None) -> None:
    """Check the checkpoint a command starts from against the command's options.

    Args:
        path: the checkpoint.
        given: the command's options (its config as a dict).
        sections: the option sections that must agree with the checkpoint's ("model", "data").
        max_steps: the step budget of a `dvo fit` that trains further from the checkpoint, or None.

    Raises:
        CheckpointError: the checkpoint cannot be read (see `load_run_checkpoint`).
        ConfigError: options differ from the checkpoint's (each listed), or nothing is left to train.
    """
    checkpoint = load_run_checkpoint(path)
    saved = saved_options(checkpoint)
    found = [c for section in sections if section in saved
             for c in conflicts(plain(given.get(section)), saved[section], section)]
    if found:
        listed = "; ".join(f"{key}: {value!r} given, {stored!r} in the checkpoint" for key, value, stored in found)
        raise ConfigError(f"{path}: the options differ from the checkpoint's: {listed} (give the checkpoint's "
                          "values, e.g. --config <its run>/config.yaml; a new run can start from its weights with "
                          "--model.init_args.init_from)")
    step = checkpoint["global_step"]
    if max_steps is not None and 0 <= max_steps <= step:
        raise ConfigError(f"checkpoint {path} is at step {step} >= max_steps {max_steps}: nothing to train; "
                          "raise --trainer.max_steps")
