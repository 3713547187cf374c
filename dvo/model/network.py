"""AdaptiveMemoryVO: encoder -> Tracking -> Remembering -> Refining (the paper's Fig. 2).

    X_t         = F(I_{t-1}, I_t)                       encoder (FlowNetS conv1..conv6)
    O_t, H_t    = U(X_t, H_{t-1});  P_{t-1,t} = SE3(O_t)  Tracking
    M           = Remember(H_1 .. H_{T-1}; motion)      Remembering (whole window: past and future views)
    P_{0,t}     = Refine(X_t, M; O^A_{t-1})             Refining

The memory is built from the whole window before Refining runs, so each absolute pose draws on past and
future views of the window (the paper's Fig. 3b).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import torch
from torch import nn

from dvo.errors import ConfigError
from dvo.geometry import integrate, pose_from_vec, vec_from_pose
from dvo.model.encoder import FlowNetEncoder, load_flownet_weights
from dvo.model.layers import choice, scaled
from dvo.model.memory import Rule, remember, select
from dvo.model.refining import AttentionSimilarity, BetaNorm, FirstGuidance, Refining
from dvo.model.standardize import PoseStats
from dvo.model.tracking import HeadNorm, Tracking

HEAD_CHANNELS = 256  # hidden channels of the SE(3) heads at width 1
# (theta_rot rad, theta_trans m) of the memory selection: numbers, or (B,) tensors, one per window.
Thresholds = tuple[float | torch.Tensor, float | torch.Tensor]


class Mode(str, Enum):
    """Ablations of the paper's Table 4."""

    TRACKING = "tracking"  # no memory, no Refining: absolute poses compose the relative ones
    NO_TEMPORAL = "no_temporal"  # alpha uniform over the filled slots
    NO_SPATIAL = "no_spatial"  # beta = 1
    FULL = "full"


class RefiningOutput(str, Enum):
    """What Refining's SE(3) head predicts (docs/model.md, "Refining's output")."""

    ABSOLUTE = "absolute"  # P_{0,t} itself, standardised per step (the paper's)
    RESIDUAL = "residual"  # a correction D_t of the composed Tracking poses: P_{0,t} = (P_{0,1} ... P_{t-1,t}) D_t


class MemoryMotion(str, Enum):
    """Which relative poses drive the memory selection when ground truth is passed to `forward`."""

    GT = "gt"
    PRED = "pred"


@dataclass
class VOOutput:
    """The network's output for a batch of windows (docs/architecture.md).

    Attributes:
        rel_vec: (B, T-1, 6) Tracking's relative pose vectors P_{t-1,t} (translation, axis-angle).
        rel_poses: (B, T-1, 4, 4) the same as matrices.
        abs_vec: (B, T-1, 6) Refining's absolute pose vectors P_{0,t}, t = 1..T-1 (`tracking` mode: of the
            composed relative poses).
        abs_poses: (B, T, 4, 4) the window's trajectory, `abs_poses[:, 0] = I`.
        alpha: (B, T-1, N) temporal attention, or None in `tracking` mode.
        beta: (B, T-1, N, C) channel attention, or None.
        stored: (B, T-1) bool, which H_t entered the memory, or None.
        slot_frame: (B, N) int64, which step t-1 each memory slot holds (-1: empty), or None; maps
            alpha's slots to frames for plots.
    """

    rel_vec: torch.Tensor
    rel_poses: torch.Tensor
    abs_vec: torch.Tensor
    abs_poses: torch.Tensor
    alpha: torch.Tensor | None = None
    beta: torch.Tensor | None = None
    stored: torch.Tensor | None = None
    slot_frame: torch.Tensor | None = None


def _fp32(x: torch.Tensor) -> torch.autocast:
    """Autocast off: under mixed precision the SE(3) maps still run in float32."""
    return torch.autocast(device_type=x.device.type, enabled=False)


class AdaptiveMemoryVO(nn.Module):
    """Deep visual odometry with adaptive memory.

    Args:
        mode: "tracking" | "no_temporal" | "no_spatial" | "full".
        width: multiplier on every channel count (encoder 64..1024, ConvLSTM hidden channels = the
            encoder's C, SE(3) heads); 1 is the paper's network.
        memory_size: N, slots of the memory.
        theta_rot: rotation threshold of the memory selection, rad (paper: KITTI 0.005, TUM 0.01).
        theta_trans: translation threshold, m (paper: KITTI 0.6, TUM 0.01).
        memory_motion: "gt" - the `motion` passed to `forward` (ground truth in training) drives the
            selection; "pred" - always Tracking's detached predictions (as at test time).
        memory_rule: "or" (either threshold) | "and" (both).
        batch_norm: FlowNetS-BN encoder, and batch norm in Refining's fusion convs.
        beta_norm: "softmax" | "sigmoid" | "cosine", see `dvo.model.refining`.
        first_guidance: "tracking" | "zeros", see `dvo.model.refining`.
        refining_output: "absolute" | "residual", see `RefiningOutput`.
        attention_temperature: tau of the temporal attention, alpha = softmax(cos / tau); 1 is the paper's.
        learn_temperature: learn tau (from `attention_temperature`), see `dvo.model.refining.AttentionTemperature`.
        attention_similarity: "cosine" (the paper's) | "centred", S of the temporal attention, see
            `dvo.model.refining.AttentionSimilarity`.
        head_norm: "none" | "layer" | "batch", the normalisation of the SE(3) heads' pooled features, see
            `dvo.model.tracking.HeadNorm`.
        head_grid: [gh, gw], the SE(3) heads pool into gh x gw cells and see where each feature is; None
            (default) pools globally, see `dvo.model.tracking.SE3Head`.
        encoder_weights: FlowNetS checkpoint loaded into the encoder (`load_flownet_weights`), or None.
        input_norm: "mean" (FlowNetS's) | "local", how the encoder normalises the frames, see
            `dvo.model.encoder.InputNorm`.

    Research switches, set only by the evidence study (docs/model.md, "Research switches"): `head_grid`,
    `attention_temperature`, `learn_temperature`, `attention_similarity`.

    The heads predict standardised pose vectors; `stats` (`dvo.model.standardize.PoseStats`, buffers saved
    with the weights) turns them into metres and radians, so every output is physical.
    """

    def __init__(
        self,
        mode: str = "full",
        width: float = 1.0,
        memory_size: int = 11,
        theta_rot: float = 0.005,
        theta_trans: float = 0.6,
        memory_motion: str = "gt",
        memory_rule: str = "or",
        batch_norm: bool = False,
        beta_norm: str = "softmax",
        first_guidance: str = "tracking",
        head_norm: str = "none",
        head_grid: list[int] | None = None,
        refining_output: str = "absolute",
        attention_temperature: float = 1.0,
        learn_temperature: bool = False,
        attention_similarity: str = "cosine",
        encoder_weights: str | None = None,
        input_norm: str = "mean",
    ) -> None:
        super().__init__()
        if width <= 0 or memory_size < 1 or theta_rot < 0 or theta_trans < 0:
            raise ConfigError(
                f"need width > 0, memory_size >= 1, thresholds >= 0; got width={width}, "
                f"memory_size={memory_size}, theta_rot={theta_rot}, theta_trans={theta_trans}"
            )
        self.mode = choice(Mode, mode, "mode")
        self.memory_motion = choice(MemoryMotion, memory_motion, "memory_motion")
        self.memory_rule = choice(Rule, memory_rule, "memory_rule")
        self.refining_output = choice(RefiningOutput, refining_output, "refining_output")
        self.memory_size, self.theta_rot, self.theta_trans = memory_size, theta_rot, theta_trans
        self.encoder = FlowNetEncoder(width, batch_norm, input_norm)
        if encoder_weights is not None:
            load_flownet_weights(self.encoder, encoder_weights)
        C, head = self.encoder.out_channels, scaled(HEAD_CHANNELS, width)
        head_norm = choice(HeadNorm, head_norm, "head_norm")
        if head_grid is not None and (len(head_grid) != 2 or min(head_grid) < 1):
            raise ConfigError(f"head_grid must be [gh, gw] with both >= 1, got {head_grid}")
        grid = None if head_grid is None else (int(head_grid[0]), int(head_grid[1]))
        self.stats = PoseStats()
        self.tracking = Tracking(C, head, head_norm, grid)
        if self.mode is not Mode.TRACKING:
            self.refining = Refining(
                C,
                head,
                temporal=self.mode is not Mode.NO_TEMPORAL,
                spatial=self.mode is not Mode.NO_SPATIAL,
                beta_norm=choice(BetaNorm, beta_norm, "beta_norm"),
                first_guidance=choice(FirstGuidance, first_guidance, "first_guidance"),
                head_norm=head_norm,
                head_grid=grid,
                batch_norm=batch_norm,
                temperature=attention_temperature,
                learn_temperature=learn_temperature,
                similarity=choice(AttentionSimilarity, attention_similarity, "attention_similarity"),
            )

    def encode(self, images: torch.Tensor) -> torch.Tensor:
        """X_t = F(I_{t-1}, I_t) for every consecutive pair.

        Args:
            images: (B, T, 3, H, W) in [0, 1], T >= 2.

        Returns:
            (B, T-1, C, ceil(H/64), ceil(W/64)).
        """
        if images.dim() != 5 or images.shape[2] != 3 or images.shape[1] < 2:
            raise ValueError(f"images must have shape (B, T >= 2, 3, H, W), got {tuple(images.shape)}")
        pairs = torch.cat([images[:, :-1], images[:, 1:]], 2)
        return self.encoder(pairs.flatten(0, 1)).unflatten(0, pairs.shape[:2])

    def forward(self, images: torch.Tensor, motion: torch.Tensor | None = None,
                thresholds: Thresholds | None = None) -> VOOutput:
        """Poses of a batch of windows.

        Args:
            images: (B, T, 3, H, W) in [0, 1], T >= 2.
            motion: (B, T-1, 4, 4) relative poses for the memory selection (used when
                `memory_motion="gt"`); None uses Tracking's detached predictions.
            thresholds: (theta_rot, theta_trans) of the memory selection, each a number or (B,), one per
                window (a batch mixing datasets); None takes the network's `theta_rot`, `theta_trans`.
        """
        return self.forward_features(self.encode(images), motion, thresholds)

    def forward_features(self, X: torch.Tensor, motion: torch.Tensor | None = None,
                         thresholds: Thresholds | None = None) -> VOOutput:
        """`forward` from encoder features X (B, T-1, C, h, w), as `StreamingVO` calls it."""
        O, z_rel = self.tracking(X)
        rel_vec = self.stats.rel_from_z(z_rel.float())
        with _fp32(X):
            rel_poses = pose_from_vec(rel_vec)
        if self.mode is Mode.TRACKING:
            with _fp32(X):
                abs_poses = integrate(rel_poses)
                return VOOutput(rel_vec, rel_poses, vec_from_pose(abs_poses[:, 1:]), abs_poses)
        if motion is None or self.memory_motion is MemoryMotion.PRED:
            motion = rel_poses.detach()
        elif motion.shape != rel_poses.shape:
            raise ValueError(f"motion must have shape {tuple(rel_poses.shape)}, got {tuple(motion.shape)}")
        theta_rot, theta_trans = (self.theta_rot, self.theta_trans) if thresholds is None else thresholds
        stored = select(motion, theta_rot, theta_trans, self.memory_rule)
        memory = remember(O, stored, self.memory_size)
        z_abs, alpha, beta = self.refining(X, memory, O[:, 0])
        with _fp32(X):
            if self.refining_output is RefiningOutput.RESIDUAL:
                # D_t in units of a frame's motion; its last layer starts near 0, so P_{0,t} starts as Tracking's
                composed = integrate(rel_poses)
                D = pose_from_vec(z_abs.float() * self.stats.rel_std)
                abs_poses = torch.cat([composed[:, :1], composed[:, 1:] @ D], 1)
                abs_vec = vec_from_pose(abs_poses[:, 1:])
            else:
                abs_vec = self.stats.abs_from_z(z_abs.float())
                identity = torch.eye(4, dtype=abs_vec.dtype, device=abs_vec.device).expand(X.shape[0], 1, 4, 4)
                abs_poses = torch.cat([identity, pose_from_vec(abs_vec)], 1)
        return VOOutput(rel_vec, rel_poses, abs_vec, abs_poses, alpha, beta, stored, memory.frame)
