"""Tables as Markdown and CSV, for `dvo report` and the sweep summaries: one formatting of values."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dvo.atomic import open_atomic

MISSING = "-"  # a cell without a value


def cell_text(value: Any) -> str:
    """A table cell: floats with 3 decimals, anything else as written."""
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def markdown(columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table of `rows` (column -> value); a column a row lacks is `MISSING`."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell_text(r.get(c, MISSING)) for c in columns) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> Path:
    """`rows` as CSV with a header, written atomically; a column a row lacks is `MISSING`. Returns `path`."""
    with open_atomic(path, newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns), restval=MISSING)
        writer.writeheader()
        writer.writerows(rows)
    return path
