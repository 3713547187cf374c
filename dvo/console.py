"""The rich console of dvo's commands: a terminal's own width, 160 columns where the output is a file or a pipe
(rich's 80 would fold the demo's and the real-footage tables into unreadable columns)."""

from __future__ import annotations

from rich.console import Console

FILE_WIDTH = 160  # columns of a table written to a log file or a pipe


def console() -> Console:
    """A Console for the command's standard output."""
    terminal = Console()
    return terminal if terminal.is_terminal else Console(width=FILE_WIDTH)
