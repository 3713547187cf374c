"""Convolutional LSTM cell (Shi et al. 2015), the recurrent unit U of Tracking and U^A of Refining."""

from __future__ import annotations

import torch
from torch import nn

from dvo.model.layers import init_msra

FORGET_BIAS = 1.0  # initial forget-gate bias: the cell starts by keeping its memory
GATES = 4  # input, forget, output, candidate

State = tuple[torch.Tensor, torch.Tensor]  # (h, c), each (B, hidden, h, w)


class ConvLSTMCell(nn.Module):
    """`O_t, (h_t, c_t) = U(X_t, (h_{t-1}, c_{t-1}))` with all four gates from one convolution.

    The output O_t is the hidden state h_t.

    Args:
        in_channels: channels of X_t.
        hidden_channels: channels of h and c.
        kernel_size: of the gate convolution (padding keeps the spatial size).
    """

    def __init__(self, in_channels: int, hidden_channels: int, kernel_size: int = 3) -> None:
        super().__init__()
        self.hidden_channels = hidden_channels
        self.gates = nn.Conv2d(
            in_channels + hidden_channels, GATES * hidden_channels, kernel_size, padding=kernel_size // 2
        )
        init_msra(self)
        assert self.gates.bias is not None  # nn.Conv2d's default bias=True
        with torch.no_grad():
            self.gates.bias[hidden_channels : 2 * hidden_channels].fill_(FORGET_BIAS)

    def forward(self, X: torch.Tensor, state: State | None = None) -> tuple[torch.Tensor, State]:
        """One step.

        Args:
            X: (B, in_channels, h, w).
            state: (h, c) of the previous step; zeros when None.

        Returns:
            O (B, hidden, h, w) and the new state (h, c).
        """
        if state is None:
            zeros = X.new_zeros(X.shape[0], self.hidden_channels, *X.shape[2:])
            state = (zeros, zeros)
        h, c = state
        i, f, o, g = self.gates(torch.cat([X, h], 1)).chunk(GATES, 1)
        c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        h = torch.sigmoid(o) * torch.tanh(c)
        return h, (h, c)
