"""BatchNorm statistics recomputed after training ("precise BN"): each layer's running mean and variance as the
plain average over many training batches instead of the exponential average of the last few (momentum 0.1
weighs the last 10 batches of 8 windows most).

Measured (study/notebook.md, "BatchNorm statistics: where the checkpoint noise comes from"): in the demo recipe
the running statistics of the last batches bias the predicted yaw rate, and the bias drifts from one
checkpoint to the next, so a run's t_rel moves by several points between checkpoints with the same weights
learned; recomputed over 100 training batches the same weights drift far less.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import torch
from torch import nn

from dvo.errors import ConfigError


def batchnorm_layers(model: nn.Module) -> list[nn.modules.batchnorm._BatchNorm]:
    """Every BatchNorm layer of `model` that keeps running statistics."""
    return [m for m in model.modules()
            if isinstance(m, nn.modules.batchnorm._BatchNorm) and m.track_running_stats]


@torch.no_grad()
def recalibrate_batchnorm(model: nn.Module, forward: Callable[[Any], object], batches: Iterable[Any]) -> int:
    """Recompute the running statistics of `model`'s BatchNorm layers over `batches`.

    Every layer's running mean and variance become the unweighted average of its batch statistics over all
    the batches (`momentum=None`); nothing else changes (weights, the layers' momentum and the model's
    train / eval mode are as before on return).

    Args:
        model: the module whose BatchNorm layers are recomputed.
        forward: runs `model` on one batch (in training mode, without gradients), e.g. a loss step.
        batches: training batches, augmented as in training.

    Returns:
        The number of batches used.

    Raises:
        ConfigError: `model` has no BatchNorm layer with running statistics, or `batches` is empty.
    """
    layers = batchnorm_layers(model)
    if not layers:
        raise ConfigError("the network has no BatchNorm layer with running statistics to recalibrate")
    momenta, training = [layer.momentum for layer in layers], model.training
    saved = [{k: v.clone() for k, v in layer.state_dict().items()} for layer in layers]
    for layer in layers:
        layer.reset_running_stats()
        layer.momentum = None
    model.train()
    count = 0
    try:
        for batch in batches:
            forward(batch)
            count += 1
        if count == 0:
            raise ConfigError("no batches to recalibrate the BatchNorm statistics from")
    except BaseException:  # the statistics it had, not a partial average
        for layer, state in zip(layers, saved, strict=True):
            layer.load_state_dict(state)
        raise
    finally:
        for layer, momentum in zip(layers, momenta, strict=True):
            layer.momentum = momentum
        model.train(training)
    return count
