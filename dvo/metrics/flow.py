"""Optical-flow end-point error (FlowNetS pretraining on FlyingChairs)."""

from __future__ import annotations

import torch
from torchmetrics import Metric


def end_point_error(flow: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-pixel end-point error `||f - f*||_2`.

    Args:
        flow: (B, 2, H, W) predicted flow (u, v), pixels.
        target: (B, 2, H, W) ground-truth flow.

    Returns:
        (B, H, W).
    """
    if flow.shape != target.shape or flow.dim() != 4 or flow.shape[1] != 2:
        raise ValueError(f"flow and target must both be (B, 2, H, W), got {tuple(flow.shape)}, {tuple(target.shape)}")
    return (flow - target).norm(dim=1)


class FlowEPE(Metric):
    """Mean end-point error over valid pixels, pooled over all batches (and DDP ranks by sum)."""

    full_state_update = False
    epe_sum: torch.Tensor
    n_pixels: torch.Tensor

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.add_state("epe_sum", default=torch.zeros((), dtype=torch.float64), dist_reduce_fx="sum")
        self.add_state("n_pixels", default=torch.zeros((), dtype=torch.float64), dist_reduce_fx="sum")

    def update(self, flow: torch.Tensor, target: torch.Tensor, valid: torch.Tensor | None = None) -> None:
        """Add a batch; `valid` (B, H, W) bool marks pixels with ground truth (all when None)."""
        epe = end_point_error(flow.double(), target.double())
        if valid is not None:
            epe = epe[valid.bool()]
        self.epe_sum += epe.sum()
        self.n_pixels += epe.numel()

    def compute(self) -> torch.Tensor:
        """Mean EPE in pixels; nan before any valid pixel."""
        return self.epe_sum / self.n_pixels
