"""Presets composed by override: a group of a `dvo fit --config` file (`trainer`, `model`, `data`) names its part
with `base:` and overrides single keys of it.

    trainer:
      base: ../trainer/cpu_demo.yaml   # the part, relative to this file
      max_steps: 1500                  # the keys that differ, at any depth
    data:
      base: ../data/synthetic_kitti.yaml
      init_args: {seq_len: 2, batch_size: 32}

resolves to the part's mapping with those keys replaced (`merged`): a mapping merges key by key, any other value
(a list included) replaces. A part may itself name a `base`. A group given as a path (`trainer: trainer/paper.yaml`)
or written out whole is jsonargparse's as before. `load` is the YAML loader of the `dvo fit` parsers
(`PARSER_MODE`): jsonargparse runs it in the folder of the file it reads, so `base` is relative to that file, and
what it returns is parsed as if the composed values had been written out.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from jsonargparse import get_loader, set_loader

from dvo.errors import ConfigError, FormatError
from dvo.yamlfile import read_mapping

BASE = "base"
GROUPS = ("trainer", "model", "data")
PARSER_MODE = "dvo_yaml"
_yaml_load = get_loader("yaml")


def merged(base: Any, override: Any) -> Any:
    """`override` on top of `base`: mappings key by key (recursively), anything else replaced."""
    if isinstance(base, dict) and isinstance(override, dict):
        return {**base, **{key: merged(base[key], value) if key in base else value for key, value in override.items()}}
    return override


def composed(group: dict[str, Any], folder: Path) -> dict[str, Any]:
    """The part `group["base"]` names (relative to `folder`), with the other keys of `group` overriding its own."""
    path = folder / str(group[BASE])
    if not path.is_file():
        raise ConfigError(f"base {group[BASE]!r}: no file {path}")
    part = read_mapping(path)
    if BASE in part:
        part = composed(part, path.parent)
    return merged(part, {key: value for key, value in group.items() if key != BASE})


def load(content: str) -> Any:
    """jsonargparse's YAML loader, with every group that names a `base` composed (relative to the working
    directory, which jsonargparse sets to the folder of the file it reads)."""
    value = _yaml_load(content)
    if isinstance(value, dict):
        for group in GROUPS:
            if isinstance(value.get(group), dict) and BASE in value[group]:
                value[group] = composed(value[group], Path.cwd())
    return value


set_loader(PARSER_MODE, load, (yaml.YAMLError, ConfigError, FormatError))
