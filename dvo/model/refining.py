"""Refining (Sec. 3.4): a second ConvLSTM that aligns each view with the memory, giving absolute poses.

For t = 1 .. T-1, with guidance G = O^A_{t-1}:

    alpha_i    = softmax_i S(G, m_i)                    temporal attention (S: cosine similarity,
                                                        slots flattened; empty slots masked out)
    beta_ij    = norm_j S(G_j, m_ij)                    channel (spatial) attention, G_j, m_ij in R^{h x w}
    M'_t       = sum_i alpha_i C(beta_i1 m_i1, ..., beta_iC m_iC)
    X'_t       = C(gamma_1 X_t1, ..., gamma_C X_tC),   gamma_j = norm_j S(G_j, X_tj)   guided observation
    X^A_t      = conv3x3(conv3x3([M'_t, X'_t]))
    O^A_t, H^A_t = U^A(X^A_t, H^A_{t-1})
    P_{0,t}    = SE3(O^A_t)

Two choices the paper leaves open (docs/model.md):

* `BetaNorm` - how beta (and gamma) is normalised over the channels. Default `softmax`: softmax over
  the C channels times C, so the weights are positive, sum to C and average 1. The paper calls beta a
  "normalized weight" as it does alpha (a softmax), and scaling by C keeps M'_t at the scale of the
  memory: equal similarities give beta = 1 exactly, the `no_spatial` ablation. `sigmoid` (independent
  gates in (0, 1)) and `cosine` (the raw similarity in [-1, 1]) are the alternatives.
* `FirstGuidance` - what guides step 1, where no O^A_0 exists. Default `tracking`: Tracking's output
  O_1. The memory slots are Tracking's hidden states (O_t = h_t), so O_1 lives in the same feature
  space and its cosine similarities are meaningful from the first step; it costs no parameters and
  works at any image size. `zeros`: a zero guidance, whose similarities are all 0, so step 1 averages
  the memory uniformly (alpha uniform) and, with `softmax`, uses beta = gamma = 1.
"""

from __future__ import annotations

import math
from enum import Enum

import torch
import torch.nn.functional as F
from torch import nn

from dvo.errors import ConfigError
from dvo.model.convlstm import ConvLSTMCell
from dvo.model.layers import conv, init_msra
from dvo.model.memory import Memory
from dvo.model.tracking import HeadNorm, SE3Head

COSINE_EPS = 1e-8  # guards the norms of all-zero maps (empty slots, zero guidance)


class BetaNorm(str, Enum):
    """Normalisation of the channel weights over the C channels."""

    SOFTMAX = "softmax"
    SIGMOID = "sigmoid"
    COSINE = "cosine"


class AttentionSimilarity(str, Enum):
    """S of the temporal attention: the paper's cosine, or the cosine after removing the memory's mean.

    `cosine` (the paper's): S(G, m_i) = cos(G, m_i). Tracking's hidden states of one window point in nearly
    the same direction, so these similarities hardly differ between slots and alpha stays uniform even at
    tau = 0.1 (docs/results.md). `centred` (an option): S = cos(G - mean, m_i - mean), the mean over the
    filled slots, so only what tells the slots apart is compared.
    """

    COSINE = "cosine"
    CENTRED = "centred"


class FirstGuidance(str, Enum):
    """The guidance of the first Refining step."""

    TRACKING = "tracking"
    ZEROS = "zeros"


def temporal_attention(G: torch.Tensor, slots: torch.Tensor, valid: torch.Tensor,
                       temperature: float | torch.Tensor = 1.0,
                       similarity: AttentionSimilarity = AttentionSimilarity.COSINE) -> torch.Tensor:
    """alpha_i = softmax over the filled slots of S(G, m_i) / temperature, both flattened over (C, h, w).

    Args:
        G: (B, C, h, w) guidance.
        slots: (B, N, C, h, w).
        valid: (B, N) bool, at least one True per sample.
        temperature: > 0; 1 is the paper's softmax of the similarities (see `AttentionTemperature`).
        similarity: S, see `AttentionSimilarity` (`cosine` is the paper's).

    Returns:
        (B, N), zero on empty slots.
    """
    g, m = G.flatten(1)[:, None], slots.flatten(2)
    if similarity is AttentionSimilarity.CENTRED:
        mask = valid[..., None].to(m.dtype)
        mean = (m * mask).sum(1, keepdim=True) / mask.sum(1, keepdim=True).clamp_min(1)
        g, m = g - mean, m - mean
    w = F.cosine_similarity(g, m, dim=-1, eps=COSINE_EPS) / temperature
    return w.masked_fill(~valid, float("-inf")).softmax(-1)


def attention_entropy(alpha: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Entropy of the temporal attention and of the uniform one over the same filled slots, nats.

    Args:
        alpha: (..., N) attention, zero on empty slots.

    Returns:
        (...) entropy -sum alpha log alpha; (...) log(number of filled slots), its maximum.
    """
    entropy = -torch.special.xlogy(alpha, alpha).sum(-1)
    return entropy, (alpha > 0).sum(-1).clamp_min(1).float().log()


def uniform_attention(valid: torch.Tensor) -> torch.Tensor:
    """alpha_i = 1 / (number of filled slots): the `no_temporal` ablation. (B, N) -> (B, N)."""
    alpha = valid.float()
    return alpha / alpha.sum(-1, keepdim=True)


def channel_weights(G: torch.Tensor, F_: torch.Tensor, norm: BetaNorm) -> torch.Tensor:
    """Normalised cosine similarity of channel j of G and channel j of each map in F_, over h x w.

    Args:
        G: (B, C, h, w).
        F_: (B, K, C, h, w).
        norm: normalisation over the C channels.

    Returns:
        (B, K, C).
    """
    s = F.cosine_similarity(G.flatten(2)[:, None], F_.flatten(3), dim=-1, eps=COSINE_EPS)
    if norm is BetaNorm.SOFTMAX:
        return s.softmax(-1) * s.shape[-1]
    if norm is BetaNorm.SIGMOID:
        return torch.sigmoid(s)
    return s


def spatial_attention(G: torch.Tensor, slots: torch.Tensor, norm: BetaNorm) -> torch.Tensor:
    """beta_ij, the channel attention on the memory: (B, C, h, w), (B, N, C, h, w) -> (B, N, C)."""
    return channel_weights(G, slots, norm)


class AttentionTemperature(nn.Module):
    """The temperature tau of the temporal attention, fixed or learned (parameterised as log tau).

    The paper's alpha is a softmax of cosine similarities in [-1, 1]: two slots' weights differ by at most
    e^2 (about 7.4) and the attention cannot single a slot out. `tau` < 1 sharpens it; tau = 1, not
    learned, is the paper's form and has no parameter (checkpoints keep their keys).
    """

    def __init__(self, tau: float = 1.0, learned: bool = False) -> None:
        super().__init__()
        if tau <= 0:
            raise ConfigError(f"attention_temperature must be > 0, got {tau}")
        self.tau = tau
        self.log_tau = nn.Parameter(torch.tensor(math.log(tau))) if learned else None

    def forward(self) -> float | torch.Tensor:
        """tau: the float, or exp(log tau) (a 0-d tensor) when learned."""
        return self.tau if self.log_tau is None else self.log_tau.exp()


class Refining(nn.Module):
    """`O^A_t, H^A_t = U^A(X^A_t, H^A_{t-1})` guided by O^A_{t-1}, and `P_{0,t} = SE3(O^A_t)`.

    Args:
        channels: C of X_t and of the memory slots (also U^A's hidden channels).
        head_channels: hidden channels of the SE(3) head.
        temporal: temporal attention; False averages the filled slots (`no_temporal`).
        spatial: channel attention on the memory; False sets beta = 1 (`no_spatial`). The guided
            re-weighting of X_t stays in both ablations.
        beta_norm: see `BetaNorm`.
        first_guidance: see `FirstGuidance`.
        head_norm: see `dvo.model.tracking.HeadNorm`.
        head_grid: pooling cells of the SE(3) head, see `dvo.model.tracking.SE3Head`.
        batch_norm: batch normalisation in the two fusion convs (the network's `batch_norm`).
        temperature: tau of the temporal attention (1 = the paper's); learn_temperature: learn it.
        similarity: S of the temporal attention, see `AttentionSimilarity`.
    """

    def __init__(
        self,
        channels: int,
        head_channels: int,
        temporal: bool = True,
        spatial: bool = True,
        beta_norm: BetaNorm | str = BetaNorm.SOFTMAX,
        first_guidance: FirstGuidance | str = FirstGuidance.TRACKING,
        head_norm: HeadNorm | str = HeadNorm.NONE,
        head_grid: tuple[int, int] | None = None,
        batch_norm: bool = False,
        temperature: float = 1.0,
        learn_temperature: bool = False,
        similarity: AttentionSimilarity | str = AttentionSimilarity.COSINE,
    ) -> None:
        super().__init__()
        self.temporal, self.spatial = temporal, spatial
        self.temperature = AttentionTemperature(temperature, learn_temperature)
        self.similarity = AttentionSimilarity(similarity)
        self.beta_norm, self.first_guidance = BetaNorm(beta_norm), FirstGuidance(first_guidance)
        self.fuse = nn.Sequential(conv(2 * channels, channels, batch_norm=batch_norm),
                                  conv(channels, channels, batch_norm=batch_norm))
        self.U_A = ConvLSTMCell(channels, channels)
        self.se3 = SE3Head(channels, head_channels, head_norm, head_grid)
        init_msra(self.fuse)

    def forward(
        self, X: torch.Tensor, memory: Memory, O_1: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Refine a window.

        Args:
            X: (B, T-1, C, h, w) encoder features.
            memory: the window's Memory, slots (B, N, C, h, w).
            O_1: (B, C, h, w) Tracking's first output (the first guidance when `first_guidance="tracking"`).

        Returns:
            z_abs (B, T-1, 6) standardised pose vectors of P_{0,t}; alpha (B, T-1, N); beta (B, T-1, N, C).
        """
        G = O_1 if self.first_guidance is FirstGuidance.TRACKING else torch.zeros_like(O_1)
        state, poses, alphas, betas = None, [], [], []
        for X_t in X.unbind(1):
            if self.temporal:
                alpha = temporal_attention(G, memory.slots, memory.valid, self.temperature(), self.similarity)
            else:
                alpha = uniform_attention(memory.valid).to(memory.slots.dtype)
            if self.spatial:
                beta = spatial_attention(G, memory.slots, self.beta_norm)
            else:
                beta = memory.slots.new_ones(memory.slots.shape[:3])
            M_t = torch.einsum("bn,bnc,bnchw->bchw", alpha, beta, memory.slots)
            X_t_guided = channel_weights(G, X_t[:, None], self.beta_norm)[:, 0, :, None, None] * X_t
            X_A_t = self.fuse(torch.cat([M_t, X_t_guided], 1))
            O_A_t, state = self.U_A(X_A_t, state)
            poses.append(self.se3(O_A_t))
            alphas.append(alpha)
            betas.append(beta)
            G = O_A_t
        return torch.stack(poses, 1), torch.stack(alphas, 1), torch.stack(betas, 1)
