"""JSON files the project writes: valid JSON (NaN and infinities become null), written atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from dvo.atomic import write_text


def without_nan(value: Any) -> Any:
    """`value` with every non-finite float (a metric without data) replaced by None (JSON null), and numpy
    scalars as Python numbers."""
    if isinstance(value, dict):
        return {k: without_nan(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [without_nan(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    return None if isinstance(value, float) and not math.isfinite(value) else value


def write_json(path: str | Path, value: Any) -> Path:
    """`value` as indented JSON with sorted keys, written atomically (`dvo.atomic`); returns the path."""
    return write_text(path, json.dumps(without_nan(value), indent=2, sort_keys=True, allow_nan=False) + "\n")
