"""JSON files the project writes: valid JSON (NaN and infinities become null), written atomically."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any


def without_nan(value: Any) -> Any:
    """`value` with every non-finite float (a metric without data) replaced by None (JSON null)."""
    if isinstance(value, dict):
        return {k: without_nan(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [without_nan(v) for v in value]
    return None if isinstance(value, float) and not math.isfinite(value) else value


def write_json(path: str | Path, value: Any) -> None:
    """`value` as indented JSON with sorted keys, through a temporary file renamed over `path`."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(without_nan(value), indent=2, sort_keys=True, allow_nan=False) + "\n")
    tmp.replace(path)
