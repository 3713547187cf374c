"""Encoder F(I_{t-1}, I_t) -> X_t: the first nine conv layers of FlowNetS (the paper's Sec. 3.1).

Layer names follow FlowNetPytorch (`conv1.0.weight`, `conv3_1.1.running_mean`, ...), so its checkpoints
load as they are (`load_flownet_weights`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from enum import Enum
from pathlib import Path
from typing import Any

import torch
from kornia.filters import gaussian_blur2d
from torch import nn

from dvo.checkpoint import load_foreign_checkpoint, state_differences
from dvo.errors import ConfigError
from dvo.model.layers import choice, conv, init_msra, scaled

FLOWNET_MEAN = (0.45, 0.432, 0.411)  # mean RGB colour FlowNetS was trained with, for images in [0, 1]


class InputNorm(str, Enum):
    """How the encoder normalises its input images (docs/model.md, "Input normalisation")."""

    MEAN = "mean"  # minus FlowNetS's mean colour, as FlowNetS was trained (the paper's)
    LOCAL = "local"  # local contrast normalisation: texture of dark and of bright regions alike


LOCAL_SIGMA = 1 / 48  # the Gaussian window of `local_contrast`, a share of the image width (4 px at 192)
LOCAL_FLOOR = 0.01  # local std (intensities in [0, 1], 2.5 grey levels) below which texture is not amplified further
LOCAL_GAIN = 0.25  # the normalised values' scale: about the spread of FlowNetS's mean-subtracted input


def local_contrast(images: torch.Tensor, sigma: float, floor: float = LOCAL_FLOOR) -> torch.Tensor:
    """Local contrast normalisation, channel by channel: `(x - mu) / sqrt(var + floor^2) * LOCAL_GAIN`, with
    mu and var the Gaussian-weighted local mean and variance (window sigma px, mirrored borders).

    The texture of a dark verge and of a bright facade reach the network at the same strength (as a CLAHE of
    the frames would make them), whatever the exposure of the camera.

    Args:
        images: (N, C, H, W) in [0, 1].
        sigma: the window's standard deviation in pixels.
        floor: local standard deviation below which the contrast is not raised further.

    Returns:
        (N, C, H, W), about zero-mean, `LOCAL_GAIN` where the local std exceeds `floor`.
    """
    k = 2 * math.ceil(3 * sigma) + 1
    window, spread = (k, k), (sigma, sigma)
    detail = images - gaussian_blur2d(images, window, spread, border_type="reflect")
    variance = gaussian_blur2d(detail * detail, window, spread, border_type="reflect")
    return detail * torch.rsqrt(variance + floor**2) * LOCAL_GAIN

# (name, in channels, out channels, kernel, stride) of FlowNetS conv1..conv6 at width 1.
FLOWNET_LAYERS = (
    ("conv1", 6, 64, 7, 2),
    ("conv2", 64, 128, 5, 2),
    ("conv3", 128, 256, 5, 2),
    ("conv3_1", 256, 256, 3, 1),
    ("conv4", 256, 512, 3, 2),
    ("conv4_1", 512, 512, 3, 1),
    ("conv5", 512, 512, 3, 2),
    ("conv5_1", 512, 512, 3, 1),
    ("conv6", 512, 1024, 3, 2),
)
PYRAMID_LAYERS = ("conv2", "conv3_1", "conv4_1", "conv5_1", "conv6")  # the skips FlowNetS's decoder reads
DOWNSAMPLING = 64  # X_t is H/64 x W/64

# Keys of a full FlowNetS checkpoint that are not part of the encoder (conv6_1 and the decoder).
DECODER_PREFIXES = ("conv6_1.", "deconv", "predict_flow", "upsampled_flow")
# Prefixes that wrap the encoder's keys in checkpoints: DataParallel, LightningModule, our networks.
WRAPPER_PREFIXES = ("module.", "model.", "network.")
ENCODER_PREFIX = "encoder."


class WeightsError(ConfigError):
    """A checkpoint does not fit the encoder: lists the missing, unexpected and mis-shaped keys."""

    def __init__(self, source: str, missing: list[str], unexpected: list[str], mismatched: list[str]) -> None:
        self.missing, self.unexpected, self.mismatched = missing, unexpected, mismatched
        parts = [f"{source}: checkpoint does not fit the FlowNetS encoder"]
        for label, keys in (("missing", missing), ("unexpected", unexpected), ("wrong shape", mismatched)):
            if keys:
                parts.append(f"{label} keys: {', '.join(keys)}")
        parts.append("(check the encoder's batch_norm and width options against the checkpoint)")
        super().__init__("; ".join(parts))


class FlowNetEncoder(nn.Module):
    """FlowNetS conv1..conv6, each conv + [batch norm] + LeakyReLU(0.1).

    Args:
        width: multiplier on every channel count (1 gives FlowNetS's 64 ... 1024).
        batch_norm: FlowNetS-BN layers (convs without bias followed by BatchNorm2d).
        input_norm: "mean" | "local", see `InputNorm`.
    """

    mean: torch.Tensor  # (1, 6, 1, 1) buffer

    def __init__(self, width: float = 1.0, batch_norm: bool = False, input_norm: str = "mean") -> None:
        super().__init__()
        self.input_norm = choice(InputNorm, input_norm, "input_norm")
        for name, c_in, c_out, k, s in FLOWNET_LAYERS:
            c_in = c_in if name == "conv1" else scaled(c_in, width)
            self.add_module(name, conv(c_in, scaled(c_out, width), k, s, batch_norm))
        self.out_channels = scaled(FLOWNET_LAYERS[-1][2], width)
        init_msra(self)  # as FlowNetS; pretrained weights replace it
        self.register_buffer("mean", torch.tensor(FLOWNET_MEAN * 2).view(1, 6, 1, 1), persistent=False)
        self.memory_format = torch.contiguous_format

    def use_channels_last(self) -> FlowNetEncoder:
        """Weights and activations in channels-last (NHWC) memory format from now on; returns self."""
        self.memory_format = torch.channels_last
        return self.to(memory_format=torch.channels_last)  # type: ignore[call-overload]  # torch's stub lacks it

    def pyramid(self, pairs: torch.Tensor) -> list[torch.Tensor]:
        """Features of conv2, conv3_1, conv4_1, conv5_1, conv6 (finest first).

        Args:
            pairs: (N, 6, H, W) two RGB images in [0, 1] stacked along channels.
        """
        if self.input_norm is InputNorm.LOCAL:
            x = local_contrast(pairs, LOCAL_SIGMA * pairs.shape[-1])
        else:
            x = pairs - self.mean
        x = x.contiguous(memory_format=self.memory_format)
        out = []
        for name, *_ in FLOWNET_LAYERS:
            x = getattr(self, name)(x)
            if name in PYRAMID_LAYERS:
                out.append(x)
        return out

    def forward(self, pairs: torch.Tensor) -> torch.Tensor:
        """X_t = F(I_{t-1}, I_t).

        Args:
            pairs: (N, 6, H, W) in [0, 1].

        Returns:
            (N, C, ceil(H/64), ceil(W/64)), C = 1024 * width.
        """
        if pairs.dim() != 4 or pairs.shape[1] != 6:
            raise ValueError(f"pairs must have shape (N, 6, H, W), got {tuple(pairs.shape)}")
        return self.pyramid(pairs)[-1]


def _encoder_keys(state: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """The encoder's entries of a checkpoint's state dict, with wrapper prefixes stripped."""
    stripped = {}
    for key, value in state.items():
        while key.startswith(WRAPPER_PREFIXES):
            key = key.split(".", 1)[1]
        stripped[key] = value
    if any(key.startswith(ENCODER_PREFIX) for key in stripped):  # one of our networks: keep its encoder
        stripped = {k.removeprefix(ENCODER_PREFIX): v for k, v in stripped.items() if k.startswith(ENCODER_PREFIX)}
    return {k: v for k, v in stripped.items() if not k.startswith(DECODER_PREFIXES)}


def load_flownet_weights(encoder: FlowNetEncoder, source: str | Path | Mapping[str, torch.Tensor]) -> FlowNetEncoder:
    """Load FlowNetS weights into `encoder`, in place.

    Accepts a FlowNetPytorch checkpoint (`.pth.tar` holding `state_dict`, with or without batch norm), a
    checkpoint of our own (Lightning `.ckpt`, keys `model.encoder.conv1.0.weight`, ...), or a state dict.
    Decoder keys of a full FlowNetS (conv6_1, deconv*, predict_flow*, upsampled_flow*) are ignored; a
    `num_batches_tracked` absent from old BN checkpoints keeps the encoder's value. Files are read with
    `weights_only=True`.

    Raises:
        WeightsError: keys missing, unexpected, or of the wrong shape.
    """
    name = str(source) if isinstance(source, str | Path) else "state dict"
    checkpoint: Mapping[str, Any] = load_foreign_checkpoint(source) if isinstance(source, str | Path) else source
    state = _encoder_keys(checkpoint.get("state_dict", checkpoint))
    own = encoder.state_dict()
    differences = state_differences(own, state)
    missing = [k for k in differences.missing if not k.endswith("num_batches_tracked")]
    unexpected = differences.unexpected
    mismatched = [f"{k} {saved} != {current}" for k, saved, current in differences.mismatched]
    if missing or unexpected or mismatched:
        raise WeightsError(name, missing, unexpected, mismatched)
    encoder.load_state_dict({**own, **state})
    return encoder
