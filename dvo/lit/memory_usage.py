"""How the evaluation windows use the memory: the share of hidden states Remembering stored and the entropy
of Refining's temporal attention against the uniform attention over the same filled slots."""

from __future__ import annotations

from collections.abc import Callable

import torch

from dvo.model.network import VOOutput
from dvo.model.refining import attention_entropy


class MemoryUsage:
    """Accumulates, over the windows of an evaluation, `memory_occupancy` (stored states / steps),
    `attention_entropy` and `attention_entropy_uniform` (mean nats per Refining step; equal values mean the
    attention does not select). Plain sums on the host, reduced over processes in `compute`: a `StreamingVO`
    `on_window` hook."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.stored = self.steps = 0.0
        self.entropy = self.uniform = self.attended = 0.0

    def __call__(self, start: int, new: range, out: VOOutput) -> None:
        if out.stored is not None:
            self.stored += float(out.stored.sum())
            self.steps += out.stored.numel()
        if out.alpha is not None:
            entropy, uniform = attention_entropy(out.alpha.float())
            self.entropy += float(entropy.sum())
            self.uniform += float(uniform.sum())
            self.attended += entropy.numel()

    def compute(self, reduce: Callable[[torch.Tensor], torch.Tensor] | None = None) -> dict[str, float]:
        """The means since the last `reset`; keys only for what was seen (none for mode `tracking`).

        Args:
            reduce: sums a (5,) float64 tensor over the processes (DDP: the strategy's sum-reduce), so that
                every rank gives the means over all evaluated windows; None on one process.
        """
        sums = torch.tensor([self.stored, self.steps, self.entropy, self.uniform, self.attended], dtype=torch.float64)
        stored, steps, entropy, uniform, attended = (reduce(sums) if reduce is not None else sums).tolist()
        values = {}
        if steps:
            values["memory_occupancy"] = stored / steps
        if attended:
            values["attention_entropy"] = entropy / attended
            values["attention_entropy_uniform"] = uniform / attended
        return values
