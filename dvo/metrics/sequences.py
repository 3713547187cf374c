"""A torchmetrics base class whose rows (segments, pairs, positions) are labelled by sequence.

All states are 1-D float64 lists reduced by concatenation, so DDP gathers them with one
`all_gather` each, and a rank that saw no data contributes the empty float64 tensor torchmetrics
creates for it. Each `update` appends its rows to the row states, the row count to `counts`, and
the sequence name, UTF-8 encoded and NUL-terminated, to `names`. After a gather every state holds
the ranks' data in the same rank order, so row i belongs to the update whose cumulative count
passes i, on every rank alike. `compute` hands the rows of each sequence, as numpy arrays, to the
numpy formulas of `dvo.core`.
"""

from __future__ import annotations

import numpy as np
import torch
from torchmetrics import Metric
from torchmetrics.utilities import dim_zero_cat


def to_numpy(x: torch.Tensor) -> np.ndarray:
    """A tensor on any device as a float64 numpy array (detached, on the CPU)."""
    return x.detach().to(device="cpu", dtype=torch.float64).numpy()


class SequenceMetric(Metric):
    """Keeps float64 rows per sequence.

    Subclasses name their row states in `ROWS` (one value per row) and `UPDATES` (one value per
    `update`, such as an alignment's scale).
    """

    ROWS: tuple[str, ...] = ()
    UPDATES: tuple[str, ...] = ()
    full_state_update = False
    counts: list[torch.Tensor]  # list states (one tensor after a DDP gather, which `_cat` takes too)
    names: list[torch.Tensor]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        for name in (*self.ROWS, *self.UPDATES, "counts", "names"):
            self.add_state(name, default=[], dist_reduce_fx="cat")
        self.set_dtype(torch.float64)

    def _append(self, sequence: str, rows: dict[str, np.ndarray], **values: float) -> None:
        """Store the (R,) `rows` of one update of `sequence` and its per-update `values`."""
        n = {len(v) for v in rows.values()}
        if len(n) != 1 or set(rows) != set(self.ROWS) or set(values) != set(self.UPDATES):
            raise ValueError(f"expected rows {self.ROWS} of one length and values {self.UPDATES}")
        for key, value in rows.items():
            getattr(self, key).append(torch.as_tensor(value, dtype=torch.float64).reshape(-1).to(self.device))
        for key, number in values.items():
            getattr(self, key).append(torch.tensor([float(number)], dtype=torch.float64, device=self.device))
        self.counts.append(torch.tensor([float(n.pop())], dtype=torch.float64, device=self.device))
        code = [*sequence.encode(), 0]
        self.names.append(torch.tensor(code, dtype=torch.float64, device=self.device))

    def _by_sequence(self) -> dict[str, tuple[dict[str, np.ndarray], dict[str, np.ndarray]]]:
        """The stored data, after any DDP gather: sequence (first-seen order) -> (rows, per-update values),
        `{state: (R,)}` of the `ROWS` states and `{state: (U,)}` of the `UPDATES` states."""
        codes = self._cat(self.names).astype(np.int64).tolist()
        update_names = np.array(bytes(codes).decode().split("\0")[:-1], dtype=object)
        row_names = np.repeat(update_names, self._cat(self.counts).astype(np.int64))
        rows = {key: self._cat(getattr(self, key)) for key in self.ROWS}
        values = {key: self._cat(getattr(self, key)) for key in self.UPDATES}
        return {
            name: ({k: v[row_names == name] for k, v in rows.items()},
                   {k: v[update_names == name] for k, v in values.items()})
            for name in dict.fromkeys(update_names.tolist())
        }

    def _cat(self, state: list[torch.Tensor] | torch.Tensor) -> np.ndarray:
        """A list state (or its gathered tensor) as one float64 array, empty when nothing was stored."""
        if isinstance(state, list) and not state:
            return np.zeros(0)
        return to_numpy(dim_zero_cat(state))
