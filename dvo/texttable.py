"""Plain-text tables for terminal output (no dependency: `dvo evaluate` starts without importing rich)."""

from __future__ import annotations


def render(title: str, columns: list[str], rows: list[list[str]]) -> str:
    """A title line, a header, a rule and the rows; the first column left-aligned, the others right-aligned.

    Args:
        title: printed above the table.
        columns: the C column headers.
        rows: each of C cells.
    """
    widths = [max([len(header), *(len(row[i]) for row in rows)]) for i, header in enumerate(columns)]

    def line(cells: list[str]) -> str:
        padded = [c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))]
        return "  ".join(padded).rstrip()

    return "\n".join([title, line(columns), "  ".join("-" * w for w in widths), *(line(row) for row in rows)])
