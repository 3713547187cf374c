"""The one rule for the names a user gives and the paths built from them.

A sequence name (`--sequences 06`, a datamodule's `train_sequences`) names one entry of a folder: it is joined
into paths (`<root>/sequences/<name>`, `<out>/<name>.txt`), so it must not climb out of them. `check_name`
refuses a name with a path separator, `.` or `..`, an absolute path, an empty one or a NUL byte; `inside` checks
that an output path stays inside its `--out` (links followed), for the writers that join names into it.
"""

from __future__ import annotations

import os
from pathlib import Path

from dvo.errors import ConfigError

_SEPARATORS = tuple(s for s in (os.sep, os.altsep, "/", "\\") if s)


def check_name(name: str) -> str:
    """`name` when it is one entry's name of a folder; ConfigError naming it otherwise (an argparse `type`)."""
    if not name:
        raise ConfigError("sequence name is empty")
    if name in (".", "..") or "\0" in name or any(s in name for s in _SEPARATORS) or os.path.isabs(name):
        raise ConfigError(f"sequence name {name!r} is not a name: no path separators, '.', '..' or absolute "
                          "paths (a KITTI id such as 06, or a TUM folder name)")
    return name


def inside(folder: str | Path, path: str | Path) -> Path:
    """`path` when it lies inside `folder` once both are resolved (links followed); ConfigError otherwise."""
    path = Path(path)
    if not path.resolve().is_relative_to(Path(folder).resolve()):
        raise ConfigError(f"{path}: lies outside the output folder {folder}")
    return path
