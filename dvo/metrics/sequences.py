"""A torchmetrics base class whose rows (segments, pairs, positions) are labelled by sequence.

All states are 1-D float64 lists reduced by concatenation, so DDP gathers them with one
`all_gather` each, and a rank that saw no data contributes the empty float64 tensor torchmetrics
creates for it. Each `update` appends its rows to the row states, the row count to `counts`, and
the sequence name, UTF-8 encoded and NUL-terminated, to `names`. After a gather every state holds
the ranks' data in the same rank order, so row i belongs to the update whose cumulative count
passes i, on every rank alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torchmetrics import Metric
from torchmetrics.utilities import dim_zero_cat


@dataclass
class Gathered:
    """Rows and per-update values of all updates (all ranks), with their sequences.

    Attributes:
        names: sequence names in first-seen order.
        rows: `{state: (R,)}` of the `ROWS` states.
        row_sequence: (R,) long, index into `names` of each row.
        values: `{state: (U,)}` of the `UPDATES` states.
        update_sequence: (U,) long, index into `names` of each update.
    """

    names: list[str]
    rows: dict[str, torch.Tensor]
    row_sequence: torch.Tensor
    values: dict[str, torch.Tensor]
    update_sequence: torch.Tensor

    def of(self, i: int) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """The rows and values of sequence `names[i]`."""
        rows = {k: v[self.row_sequence == i] for k, v in self.rows.items()}
        return rows, {k: v[self.update_sequence == i] for k, v in self.values.items()}


class SequenceMetric(Metric):
    """Keeps float64 rows per sequence.

    Subclasses name their row states in `ROWS` (one value per row) and `UPDATES` (one value per
    `update`, such as an alignment's scale).
    """

    ROWS: tuple[str, ...] = ()
    UPDATES: tuple[str, ...] = ()
    full_state_update = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        for name in (*self.ROWS, *self.UPDATES, "counts", "names"):
            self.add_state(name, default=[], dist_reduce_fx="cat")
        self.set_dtype(torch.float64)

    def _append(self, sequence: str, rows: dict[str, torch.Tensor], **values: float) -> None:
        """Store the (R,) `rows` of one update of `sequence` and its per-update `values`."""
        n = {len(v) for v in rows.values()}
        if len(n) != 1 or set(rows) != set(self.ROWS) or set(values) != set(self.UPDATES):
            raise ValueError(f"expected rows {self.ROWS} of one length and values {self.UPDATES}")
        for key, value in rows.items():
            getattr(self, key).append(value.detach().to(device=self.device, dtype=torch.float64).reshape(-1))
        for key, value in values.items():
            getattr(self, key).append(torch.tensor([float(value)], dtype=torch.float64, device=self.device))
        self.counts.append(torch.tensor([float(n.pop())], dtype=torch.float64, device=self.device))
        code = [*sequence.encode(), 0]
        self.names.append(torch.tensor(code, dtype=torch.float64, device=self.device))

    def _gathered(self) -> Gathered:
        """The stored data, after any DDP gather, grouped by sequence."""
        codes = self._cat(self.names).long().tolist()
        update_names = bytes(codes).decode().split("\0")[:-1]
        names = list(dict.fromkeys(update_names))
        update_sequence = torch.tensor([names.index(n) for n in update_names], dtype=torch.long, device=self.device)
        return Gathered(
            names=names,
            rows={key: self._cat(getattr(self, key)) for key in self.ROWS},
            row_sequence=torch.repeat_interleave(update_sequence, self._cat(self.counts).long()),
            values={key: self._cat(getattr(self, key)) for key in self.UPDATES},
            update_sequence=update_sequence,
        )

    def _cat(self, state: list[torch.Tensor] | torch.Tensor) -> torch.Tensor:
        """A list state (or its gathered tensor) as one float64 tensor, empty when nothing was stored."""
        if isinstance(state, list) and not state:
            return torch.zeros(0, dtype=torch.float64, device=self.device)
        return dim_zero_cat(state).double()


def average(per_sequence: dict[str, dict], keys: tuple[str, ...]) -> dict[str, float]:
    """Plain mean over sequences of each key (the papers' "Avg" row); nan without sequences."""
    if not per_sequence:
        return dict.fromkeys(keys, math.nan)
    return {k: sum(v[k] for v in per_sequence.values()) / len(per_sequence) for k in keys}
