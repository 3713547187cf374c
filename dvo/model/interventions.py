"""Test-time interventions on Refining: what a trained network's memory and correction change.

With the weights fixed, one part of Refining is switched off while the network runs (study/notebook.md, "What
the memory changes at test time"; `study/scripts/interventions.py` scores them on a run's test set):

* `uniform` - alpha uniform over the filled slots (the `no_temporal` path, the same weights);
* `zeroed` - the memory's slots zeroed before Refining reads them (alpha then uniform too);
* `no_correction` - Refining's output zeroed: with `refining_output: residual` the correction D_t is the
  identity, so P_{0,t} is Tracking's composed poses.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from enum import Enum
from typing import Any

import torch

from dvo.errors import ConfigError
from dvo.model.memory import Memory
from dvo.model.network import AdaptiveMemoryVO, Mode, RefiningOutput


class Intervention(str, Enum):
    """Which part of Refining is switched off."""

    UNIFORM = "uniform"
    ZEROED = "zeroed"
    NO_CORRECTION = "no_correction"


def _zero_memory(_: torch.nn.Module, args: tuple[Any, ...]) -> tuple[Any, ...]:
    X, memory, O_1 = args
    return X, Memory(torch.zeros_like(memory.slots), memory.valid, memory.frame), O_1


def _no_correction(_: torch.nn.Module, args: tuple[Any, ...],
                   out: tuple[torch.Tensor, ...]) -> tuple[torch.Tensor, ...]:
    return torch.zeros_like(out[0]), *out[1:]


def applicable(network: AdaptiveMemoryVO) -> list[Intervention]:
    """The interventions `network` allows (none for `tracking`; `no_correction` only on a residual output)."""
    if network.mode is Mode.TRACKING:
        return []
    return [i for i in Intervention
            if i is not Intervention.NO_CORRECTION or network.refining_output is RefiningOutput.RESIDUAL]


@contextlib.contextmanager
def intervene(network: AdaptiveMemoryVO, intervention: Intervention | str) -> Iterator[None]:
    """Inside, `network` runs with `intervention`; on leaving it is as before.

    Raises:
        ConfigError: a `tracking` network (it has no Refining), or `no_correction` on an `absolute` output
            (zero there is the mean pose of the training split, not Tracking's).
    """
    intervention = Intervention(intervention)
    if network.mode is Mode.TRACKING:
        raise ConfigError("a tracking-mode network has no Refining to intervene on")
    if intervention not in applicable(network):
        raise ConfigError("no_correction needs refining_output: residual (an absolute output has no correction)")
    refining = network.refining
    temporal, handle = refining.temporal, None
    if intervention is Intervention.UNIFORM:
        refining.temporal = False
    elif intervention is Intervention.ZEROED:
        handle = refining.register_forward_pre_hook(_zero_memory)
    else:
        handle = refining.register_forward_hook(_no_correction)
    try:
        yield
    finally:
        refining.temporal = temporal
        if handle is not None:
            handle.remove()
