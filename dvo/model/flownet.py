"""FlowNetS (Dosovitskiy et al. 2015) on top of the encoder, for pretraining it on FlyingChairs.

Module names follow FlowNetPytorch (`deconv5`, `predict_flow6`, `upsampled_flow6_to_5`, ...); the encoder
sits under `encoder.` so that `load_flownet_weights` reads its weights back from our checkpoints.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from dvo.model.encoder import FlowNetEncoder
from dvo.model.layers import LEAKY_SLOPE, conv, init_msra, scaled

DIV_FLOW = 20.0  # FlowNet predicts flow / 20
FLOW_CHANNELS = 2


def _deconv(in_channels: int, out_channels: int) -> nn.Sequential:
    return nn.Sequential(
        nn.ConvTranspose2d(in_channels, out_channels, 4, 2, 1, bias=False), nn.LeakyReLU(LEAKY_SLOPE, inplace=True)
    )


def _predict_flow(in_channels: int) -> nn.Conv2d:
    return nn.Conv2d(in_channels, FLOW_CHANNELS, 3, 1, 1, bias=False)


def _upsample_flow() -> nn.ConvTranspose2d:
    return nn.ConvTranspose2d(FLOW_CHANNELS, FLOW_CHANNELS, 4, 2, 1, bias=False)


def _crop_like(x: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    return x[..., : target.shape[-2], : target.shape[-1]]


class FlowNetS(nn.Module):
    """FlowNetS: encoder conv1..conv6, conv6_1, and the refinement decoder with flows at 5 scales.

    Args:
        width: channel multiplier, as in the VO network (the same encoder).
        batch_norm: FlowNetS-BN.
        div_flow: the flows are predicted divided by this (FlowNet's 20).
        input_norm: the encoder's input normalisation, see `dvo.model.encoder.InputNorm`.
    """

    def __init__(self, width: float = 1.0, batch_norm: bool = False, div_flow: float = DIV_FLOW,
                 input_norm: str = "mean") -> None:
        super().__init__()
        self.div_flow = div_flow
        self.encoder = FlowNetEncoder(width, batch_norm, input_norm)
        c128, c256, c512, c1024 = (scaled(c, width) for c in (128, 256, 512, 1024))
        c64 = scaled(64, width)
        self.conv6_1 = conv(c1024, c1024, batch_norm=batch_norm)
        self.deconv5 = _deconv(c1024, c512)
        self.deconv4 = _deconv(c512 + c512 + FLOW_CHANNELS, c256)
        self.deconv3 = _deconv(c512 + c256 + FLOW_CHANNELS, c128)
        self.deconv2 = _deconv(c256 + c128 + FLOW_CHANNELS, c64)
        self.predict_flow6 = _predict_flow(c1024)
        self.predict_flow5 = _predict_flow(c512 + c512 + FLOW_CHANNELS)
        self.predict_flow4 = _predict_flow(c512 + c256 + FLOW_CHANNELS)
        self.predict_flow3 = _predict_flow(c256 + c128 + FLOW_CHANNELS)
        self.predict_flow2 = _predict_flow(c128 + c64 + FLOW_CHANNELS)
        self.upsampled_flow6_to_5 = _upsample_flow()
        self.upsampled_flow5_to_4 = _upsample_flow()
        self.upsampled_flow4_to_3 = _upsample_flow()
        self.upsampled_flow3_to_2 = _upsample_flow()
        init_msra(self)

    def forward(self, pairs: torch.Tensor) -> list[torch.Tensor]:
        """Multi-scale flows (divided by `div_flow`), finest first: flow2 (H/4) ... flow6 (H/64).

        Args:
            pairs: (B, 6, H, W) two RGB images in [0, 1].

        Returns:
            five (B, 2, H/2^s, W/2^s) tensors, s = 2..6.
        """
        conv2, conv3, conv4, conv5, conv6 = self.encoder.pyramid(pairs)
        x = self.conv6_1(conv6)
        flows = [self.predict_flow6(x)]
        steps = (
            (conv5, self.deconv5, self.upsampled_flow6_to_5, self.predict_flow5),
            (conv4, self.deconv4, self.upsampled_flow5_to_4, self.predict_flow4),
            (conv3, self.deconv3, self.upsampled_flow4_to_3, self.predict_flow3),
            (conv2, self.deconv2, self.upsampled_flow3_to_2, self.predict_flow2),
        )
        for skip, deconv, upsample, predict in steps:
            x = torch.cat([skip, _crop_like(deconv(x), skip), _crop_like(upsample(flows[-1]), skip)], 1)
            flows.append(predict(x))
        return flows[::-1]

    def flow(self, pairs: torch.Tensor) -> torch.Tensor:
        """Full-resolution flow in pixels: flow2 upsampled bilinearly and times `div_flow`.

        Args:
            pairs: (B, 6, H, W).

        Returns:
            (B, 2, H, W).
        """
        flow2 = self(pairs)[0]
        return self.div_flow * F.interpolate(flow2, pairs.shape[-2:], mode="bilinear", align_corners=False)
