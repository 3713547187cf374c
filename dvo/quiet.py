"""A quiet console: what dvo means to say, Lightning's progress bar and real warnings, not the notes of the
libraries underneath that a user of dvo cannot act on (`quiet`, around every `dvo` command).

Each entry names the note it drops and why it is noise here; tests/test_quiet.py runs fit, test and export and
fails on any warning line that is not dvo's own (`unexpected_warnings`).
"""

from __future__ import annotations

import logging
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

# Python warnings (a regular expression matched at the start of the message).
WARNINGS = (
    "LightningCLI's args parameter is intended",  # dvo.cli passes the arguments it was given
    "You have overridden `on_after_batch_transfer`",  # VOModule augments there on purpose (dvo.data.augment)
    r"`isinstance\(treespec, LeafSpec\)` is deprecated",  # torch's pytree, called by Lightning and torch.export
    "The dirpath has changed from",  # `dvo test --name`: a checkpoint of another run, whose best score is not needed
    "Detected pickle protocol",  # torch's weights-only loader before dvo's own error names the checkpoint
    "The `srun` command is available on your system but is not used",  # `dvo sweep --launcher slurm` uses sbatch
)
# Log records of Lightning (matched anywhere in the message).
LOGS = (
    "try installing [litlogger]",  # an advertisement, on every run
    "Trainer already configured with model summary callbacks",  # dvo's own (dvo.lit.callbacks.ParameterSummary)
)
LOGGERS = ("lightning.pytorch.utilities.rank_zero", "lightning.fabric.utilities.rank_zero")


class _DropNotes(logging.Filter):
    """Drops the log records that hold one of `LOGS`."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        return not any(note in message for note in LOGS)


@contextmanager
def quiet() -> Iterator[None]:
    """The body without the notes of `WARNINGS` and `LOGS` (the filters are restored after it)."""
    drop = _DropNotes()
    loggers = [logging.getLogger(name) for name in LOGGERS]
    with warnings.catch_warnings():
        for message in WARNINGS:
            warnings.filterwarnings("ignore", message=message)
        for logger in loggers:
            logger.addFilter(drop)
        try:
            yield
        finally:
            for logger in loggers:
                logger.removeFilter(drop)


# A line of a captured console that is a warning: Python's `file:line: SomethingWarning: ...`, a logged warning or
# wandb's (`wandb: WARNING ...`).
WARNING_LINE = re.compile(r"(Warning: |^WARNING|^\[?warn|^wandb: WARNING)", re.IGNORECASE)


def unexpected_warnings(text: str, expected: tuple[str, ...] = ()) -> list[str]:
    """The warning lines of the console output `text` that hold none of `expected` (the tests' check)."""
    return [line for line in text.splitlines()
            if WARNING_LINE.search(line.strip()) and not any(e in line for e in expected)]
