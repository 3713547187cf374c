"""Tracking (Sec. 3.2): a ConvLSTM over X_t and an SE(3) head giving the relative poses P_{t-1,t}."""

from __future__ import annotations

from enum import Enum

import torch
import torch.nn.functional as F
from torch import nn

from dvo.model.convlstm import ConvLSTMCell
from dvo.model.layers import LEAKY_SLOPE, init_msra

POSE_DIM = 6  # translation (m), axis-angle (rad)
POSE_OUTPUT_GAIN = 0.01  # scales the MSRA init of the last layer: first predictions close to identity


class HeadNorm(str, Enum):
    """Normalisation of the SE(3) head's pooled features before its linear layer.

    `batch`: batch normalisation without affine over the batch (running statistics at evaluation). It
    brings the pooled features, whose scale differs between the heads (Refining's were 10x smaller than
    Tracking's and its head learned nothing in 450 steps without it), to unit variance, while features
    that do not vary across samples (a collapsed trunk) become 0: the output is then a visible constant.
    `layer`: layer normalisation without affine (an earlier default, kept to load its checkpoints): it
    rescales each sample's features to unit variance, so a collapsed trunk still emits a plausible
    typical speed and hides the collapse (docs/model.md). `none`: the linear layer alone.
    """

    NONE = "none"
    LAYER = "layer"
    BATCH = "batch"


class SE3Head(nn.Module):
    """The SE(3) layer: O (B, C, h, w) -> standardised pose vector (B, 6) = (translation, axis-angle).

    conv3x3 + LeakyReLU, pooling, [normalisation], linear. The network maps the vector to metres and
    radians (`PoseStats`), and the pose matrix is `geometry.pose_from_vec` of that, the exponential map
    of SO(3) on the rotation part.

    Pooling: `grid` None averages over the whole map (global average pooling), so the linear layer sees
    what features are present and not where; a grid (gh, gw) averages into gh x gw cells (adaptive
    average pooling) and flattens them, so the linear layer also sees where each feature is (the left
    half's flow against the right half's: expansion, parallax). Both work at any image size, as the paper
    asks of its network ("no requirement of compressing features into vectors"); at a map of exactly
    gh x gw the grid is the flattened map.

    Args:
        in_channels: C.
        hidden_channels: channels of the conv.
        norm: see `HeadNorm`.
        grid: (gh, gw) cells of the pooling, or None for global average pooling.
    """

    def __init__(self, in_channels: int, hidden_channels: int, norm: HeadNorm | str = HeadNorm.NONE,
                 grid: tuple[int, int] | None = None) -> None:
        super().__init__()
        self.norm = HeadNorm(norm)
        self.grid = None if grid is None else (int(grid[0]), int(grid[1]))
        features = hidden_channels * (1 if self.grid is None else self.grid[0] * self.grid[1])
        if self.norm is HeadNorm.BATCH:
            self.batch_norm = nn.BatchNorm1d(features, affine=False)
        self.conv = nn.Sequential(
            nn.Conv2d(in_channels, hidden_channels, 3, padding=1), nn.LeakyReLU(LEAKY_SLOPE, inplace=True)
        )
        self.fc = nn.Linear(features, POSE_DIM)
        init_msra(self)
        with torch.no_grad():
            self.fc.weight.mul_(POSE_OUTPUT_GAIN)

    def forward(self, O: torch.Tensor) -> torch.Tensor:
        """(B, C, h, w) -> (B, 6)."""
        hidden = self.conv(O)
        pooled = hidden.mean(dim=(2, 3)) if self.grid is None else F.adaptive_avg_pool2d(hidden, self.grid).flatten(1)
        if self.norm is HeadNorm.LAYER:
            pooled = F.layer_norm(pooled, pooled.shape[-1:])
        elif self.norm is HeadNorm.BATCH:
            pooled = self.batch_norm(pooled)
        return self.fc(pooled)


class Tracking(nn.Module):
    """`O_t, H_t = U(X_t, H_{t-1})`, `P_{t-1,t} = SE3(O_t)`.

    Args:
        channels: C of X_t, also the hidden channels of U (the Refining's channel attention compares
            channel j of its guidance with channel j of X_t and of the memory, so all three share C).
        head_channels: hidden channels of the SE(3) head.
        head_norm: see `HeadNorm`.
        head_grid: pooling cells of the SE(3) head, see `SE3Head`.
    """

    def __init__(self, channels: int, head_channels: int, head_norm: HeadNorm | str = HeadNorm.NONE,
                 head_grid: tuple[int, int] | None = None) -> None:
        super().__init__()
        self.U = ConvLSTMCell(channels, channels)
        self.se3 = SE3Head(channels, head_channels, head_norm, head_grid)

    def forward(self, X: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Run over a window.

        Args:
            X: (B, T-1, C, h, w) encoder features X_1 .. X_{T-1}.

        Returns:
            O (B, T-1, C, h, w), the outputs O_t (= the hidden states h_t that the memory stores), and
            z_rel (B, T-1, 6), the standardised relative pose vectors of P_{t-1,t}.
        """
        outputs: list[torch.Tensor] = []
        state = None
        for X_t in X.unbind(1):
            O_t, state = self.U(X_t, state)
            outputs.append(O_t)
        O = torch.stack(outputs, 1)
        return O, self.se3(O.flatten(0, 1)).unflatten(0, O.shape[:2])
