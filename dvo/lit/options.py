"""What `dvo fit | validate | test | predict` check in their options before anything is built, so that a mistake
is one line in dvo's words (`dvo.errors`), not a traceback from deep inside Lightning, jsonargparse or the model.

jsonargparse checks the types of the options; `check_values` checks what a type lets through (a width of 0,
`--trainer.max_steps -5`, a GPU accelerator on a machine without one), `check_config_files` the YAML of every
`--config` before jsonargparse reads it (its own error names no file and comes after a page of usage), and
`usage_error` puts the options that do not parse on one line.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from jsonargparse import Namespace

from dvo.errors import ConfigError, UsageError
from dvo.yamlfile import read_mapping

NETWORK = "model.init_args.network.init_args"  # the network's options inside `model` (VOModule)
CONFIG_FLAGS = ("-c", "--config")

# option -> (test of its value, what it must be); an option that is absent or None is not checked.
RULES: dict[str, tuple[Callable[[Any], bool], str]] = {
    "trainer.max_steps": (lambda v: v >= -1, "a number of steps >= 0, or -1 for no limit"),
    "trainer.min_steps": (lambda v: v >= 0, "a number of steps >= 0"),
    "trainer.max_epochs": (lambda v: v >= -1, "a number of epochs >= 0, or -1 for no limit"),
    "trainer.min_epochs": (lambda v: v >= 0, "a number of epochs >= 0"),
    "trainer.log_every_n_steps": (lambda v: v >= 1, "a number of steps >= 1"),
    "trainer.accumulate_grad_batches": (lambda v: v >= 1, "a number of batches >= 1"),
    "trainer.num_nodes": (lambda v: v >= 1, "a number of machines >= 1"),
    f"{NETWORK}.width": (lambda v: v > 0, "a channel multiplier > 0 (1: the paper's widths)"),
    f"{NETWORK}.memory_size": (lambda v: v >= 1, "a number of memory slots >= 1"),
    f"{NETWORK}.theta_rot": (lambda v: v >= 0, "a rotation threshold >= 0 (radians)"),
    f"{NETWORK}.theta_trans": (lambda v: v >= 0, "a translation threshold >= 0 (metres)"),
    "data.init_args.seq_len": (lambda v: v >= 2, "a window of at least 2 frames (one pair)"),
    "data.init_args.stride": (lambda v: v >= 1, "a number of frames >= 1"),
}
GPU_ACCELERATORS = ("gpu", "cuda")


def _value(cfg: Namespace, key: str) -> Any:
    """The value of the dotted option `key` in `cfg`, None when absent."""
    found: Any = cfg
    for part in key.split("."):
        found = found.get(part) if isinstance(found, Namespace) else None
    return found


def check_values(cfg: Namespace) -> None:
    """Refuse the option values of a parsed subcommand `cfg` that its types let through.

    Raises:
        ConfigError: naming the option, its value and what it must be.
    """
    for key, (test, must) in RULES.items():
        value = _value(cfg, key)
        if isinstance(value, int | float) and not isinstance(value, bool) and not test(value):
            raise ConfigError(f"--{key} {value}: must be {must}")
    accelerator = _value(cfg, "trainer.accelerator")
    if isinstance(accelerator, str) and accelerator in GPU_ACCELERATORS and not torch.cuda.is_available():
        raise ConfigError(f"--trainer.accelerator {accelerator}: {no_cuda()}; use --trainer.accelerator cpu")


def no_cuda() -> str:
    """Why CUDA cannot be used here: this torch has no CUDA, or no GPU is visible to it."""
    if torch.version.cuda is None:
        return f"this torch ({torch.__version__}) is built for the CPU only"
    return f"no CUDA GPU is visible (torch {torch.__version__}, CUDA {torch.version.cuda})"


def config_files(argv: list[str]) -> list[Path]:
    """The files of every `--config` / `-c` in the command line `argv` (`--config FILE`, `--config=FILE`)."""
    files = [Path(argv[i + 1]) for i, arg in enumerate(argv[:-1]) if arg in CONFIG_FLAGS]
    return files + [Path(arg.split("=", 1)[1]) for arg in argv if arg.startswith("--config=")]


def check_config_files(argv: list[str]) -> None:
    """Read the YAML of every `--config` file of `argv` that exists (jsonargparse says which do not).

    Raises:
        FormatError: a file is not YAML (a tag such as `!!python/object/apply` included: nothing is constructed),
            not UTF-8, or not a mapping; naming the file and line.
    """
    for path in config_files(argv):
        if path.is_file():
            read_mapping(path)


# jsonargparse's complaint about the class given for a subclass option (`model`, `data`), inside its list of
# the union's subtypes that did not fit.
_CLASS_PROBLEM = re.compile(r"- Problem with given class_path '([^']+)':\n(.*?)(?=^\s*- |\Z)", re.DOTALL | re.MULTILINE)


def one_line(error: str) -> str:
    """jsonargparse's error on one line; for a subclass option, only what the given class's parser said."""
    if found := _CLASS_PROBLEM.search(error):
        error = f"{error.splitlines()[0]} {found.group(1)}: {found.group(2)}"
    return " ".join(error.split())


def usage_error(error: Exception) -> UsageError:
    """The `UsageError` of options that jsonargparse refuses (its `ArgumentError`), on one line."""
    return UsageError(one_line(str(error)))
