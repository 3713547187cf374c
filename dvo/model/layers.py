"""Building blocks shared by the modules of the network: FlowNet's conv block, width scaling, MSRA init."""

from __future__ import annotations

from enum import Enum
from typing import TypeVar

from torch import nn

from dvo.errors import ConfigError

E = TypeVar("E", bound=Enum)

LEAKY_SLOPE = 0.1  # FlowNetS's LeakyReLU slope, used by every conv block of the network


def scaled(channels: int, width: float) -> int:
    """Channel count `channels` under the width multiplier (at least 1)."""
    return max(1, round(channels * width))


def conv(in_channels: int, out_channels: int, kernel_size: int = 3, stride: int = 1, batch_norm: bool = False):
    """FlowNetS's conv block: Conv2d (padding (k-1)//2) [+ BatchNorm2d] + LeakyReLU(0.1).

    The `nn.Sequential` indices (0 conv, 1 batch norm) give FlowNetPytorch's state-dict keys.
    """
    layers: list[nn.Module] = [
        nn.Conv2d(in_channels, out_channels, kernel_size, stride, (kernel_size - 1) // 2, bias=not batch_norm)
    ]
    if batch_norm:
        layers.append(nn.BatchNorm2d(out_channels))
    layers.append(nn.LeakyReLU(LEAKY_SLOPE, inplace=True))
    return nn.Sequential(*layers)


def init_msra(module: nn.Module) -> None:
    """MSRA (He et al. 2015) init of every conv / linear weight under `module`, zero biases."""
    for m in module.modules():
        if isinstance(m, nn.Conv2d | nn.ConvTranspose2d | nn.Linear):
            nn.init.kaiming_normal_(m.weight, a=LEAKY_SLOPE, nonlinearity="leaky_relu")
            if m.bias is not None:
                nn.init.zeros_(m.bias)


def choice(enum: type[E], value: str, option: str) -> E:
    """`enum(value)`, or a ConfigError naming `option` and the choices."""
    try:
        return enum(value)
    except ValueError:
        choices = ", ".join(repr(e.value) for e in enum)
        raise ConfigError(f"{option} must be one of {choices}, got {value!r}") from None
