"""Tracking (Sec. 3.2): a ConvLSTM over X_t and an SE(3) head giving the relative poses P_{t-1,t}."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from dvo.model.convlstm import ConvLSTMCell
from dvo.model.layers import LEAKY_SLOPE, init_msra

POSE_DIM = 6  # translation (m), axis-angle (rad)
POSE_OUTPUT_GAIN = 0.01  # scales the MSRA init of the last layer: first predictions close to identity


class SE3Head(nn.Module):
    """The SE(3) layer: O (B, C, h, w) -> pose vector (B, 6) = (translation, axis-angle).

    conv3x3 + LeakyReLU, global average pooling (any image size), layer normalisation (no affine),
    linear. The pose matrix is `geometry.pose_from_vec` of the vector, the exponential map of SO(3) on
    the rotation part.

    The normalisation is ours (the paper's supplementary, which details the layers, is not public):
    pooled ConvLSTM outputs are small (|h| < 1, averaged over the map), so without it the linear layer
    needs thousands of steps before its output reaches metre-scale translations; with it, a few
    hundred (docs/model.md).

    Args:
        in_channels: C.
        hidden_channels: channels of the conv.
    """

    def __init__(self, in_channels: int, hidden_channels: int) -> None:
        super().__init__()
        self.conv = nn.Sequential(
            nn.Conv2d(in_channels, hidden_channels, 3, padding=1), nn.LeakyReLU(LEAKY_SLOPE, inplace=True)
        )
        self.fc = nn.Linear(hidden_channels, POSE_DIM)
        init_msra(self)
        with torch.no_grad():
            self.fc.weight.mul_(POSE_OUTPUT_GAIN)

    def forward(self, O: torch.Tensor) -> torch.Tensor:
        """(B, C, h, w) -> (B, 6)."""
        pooled = self.conv(O).mean(dim=(2, 3))
        return self.fc(F.layer_norm(pooled, pooled.shape[-1:]))


class Tracking(nn.Module):
    """`O_t, H_t = U(X_t, H_{t-1})`, `P_{t-1,t} = SE3(O_t)`.

    Args:
        channels: C of X_t, also the hidden channels of U (the Refining's channel attention compares
            channel j of its guidance with channel j of X_t and of the memory, so all three share C).
        head_channels: hidden channels of the SE(3) head.
    """

    def __init__(self, channels: int, head_channels: int) -> None:
        super().__init__()
        self.U = ConvLSTMCell(channels, channels)
        self.se3 = SE3Head(channels, head_channels)

    def forward(self, X: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Run over a window.

        Args:
            X: (B, T-1, C, h, w) encoder features X_1 .. X_{T-1}.

        Returns:
            O (B, T-1, C, h, w), the outputs O_t (= the hidden states h_t that the memory stores), and
            rel_vec (B, T-1, 6), the relative pose vectors P_{t-1,t}.
        """
        O, state = [], None
        for X_t in X.unbind(1):
            O_t, state = self.U(X_t, state)
            O.append(O_t)
        O = torch.stack(O, 1)
        return O, self.se3(O.flatten(0, 1)).unflatten(0, O.shape[:2])
