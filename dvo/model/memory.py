"""Remembering (Sec. 3.3): motion-based selection of Tracking's hidden states into a memory of N slots.

H_1 is always stored. A later H_t is stored when the motion from the latest stored view to view t,
accumulated from the relative poses, reaches theta_rot (its rotation angle, rad) or theta_trans (the
norm of its translation, m); with `rule="and"` both must be reached. When more than N states were
stored, the oldest leave: the memory holds the last N stored states, oldest first.

Everything is vectorised over the batch: each sample stores its own frames; the only Python loop runs
over the T-1 steps of the window, on 4x4 matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import torch

from dvo.geometry import so3_log

EMPTY = -1  # frame index of an empty slot


class Rule(str, Enum):
    """How the rotation and translation tests combine."""

    OR = "or"
    AND = "and"


@dataclass
class Memory:
    """The memory M = {m_1 .. m_N} of one window.

    Attributes:
        slots: (B, N, C, h, w) stored hidden states, oldest first; empty slots are zero.
        valid: (B, N) bool, filled slots.
        frame: (B, N) int64, index (0-based, into the window's T-1 steps) of each slot's state, -1 if empty.
    """

    slots: torch.Tensor
    valid: torch.Tensor
    frame: torch.Tensor


def select(motion: torch.Tensor, theta_rot: float | torch.Tensor, theta_trans: float | torch.Tensor,
           rule: Rule | str = Rule.OR) -> torch.Tensor:
    """Which hidden states enter the memory.

    Args:
        motion: (B, T-1, 4, 4) relative poses P_{t-1,t}, t = 1..T-1 (`motion[:, j]` drives H_{j+1}).
        theta_rot: rotation threshold, radians: one for all windows or (B,), one per window.
        theta_trans: translation threshold, metres: one or (B,).
        rule: "or" (either threshold reached) or "and" (both).

    Returns:
        (B, T-1) bool, True where H_t is stored; column 0 (H_1) is always True.
    """
    if motion.dim() != 4 or motion.shape[-2:] != (4, 4):
        raise ValueError(f"motion must have shape (B, T-1, 4, 4), got {tuple(motion.shape)}")
    rule = Rule(rule)
    B, steps = motion.shape[:2]
    eye = torch.eye(4, dtype=motion.dtype, device=motion.device).expand(B, 4, 4)
    stored = [torch.ones(B, dtype=torch.bool, device=motion.device)]
    T_s_t = eye  # motion from the latest stored view s to the current view t
    for j in range(1, steps):
        T_s_t = T_s_t @ motion[:, j]
        far_rot = so3_log(T_s_t[:, :3, :3]).norm(dim=-1) >= theta_rot
        far_trans = T_s_t[:, :3, 3].norm(dim=-1) >= theta_trans
        store = far_rot | far_trans if rule is Rule.OR else far_rot & far_trans
        stored.append(store)
        T_s_t = torch.where(store[:, None, None], eye, T_s_t)
    return torch.stack(stored, 1)


def remember(H: torch.Tensor, stored: torch.Tensor, capacity: int) -> Memory:
    """Write the selected states into a memory of `capacity` slots; the oldest leave when it is full.

    Args:
        H: (B, T-1, C, h, w) hidden states H_1 .. H_{T-1}.
        stored: (B, T-1) bool from `select`.
        capacity: N.

    Returns:
        the Memory (gradients flow from the slots back to H).
    """
    B, steps = stored.shape
    rank = stored.cumsum(1) - 1  # position of each stored state among the stored ones
    dropped = (stored.sum(1, keepdim=True) - capacity).clamp(min=0)  # oldest ones that overflowed
    keep = stored & (rank >= dropped)
    slot = torch.where(keep, rank - dropped, capacity)  # column `capacity` collects the rest
    steps_index = torch.arange(steps, device=H.device).expand(B, steps)
    frame = torch.full((B, capacity + 1), EMPTY, dtype=torch.long, device=H.device)
    frame = frame.scatter(1, slot, torch.where(keep, steps_index, EMPTY))[:, :capacity]
    valid = frame != EMPTY
    index = frame.clamp(min=0)[:, :, None, None, None].expand(-1, -1, *H.shape[2:])
    slots = H.gather(1, index) * valid[:, :, None, None, None].to(H.dtype)
    return Memory(slots, valid, frame)
