"""Augmentation on the device, after batch transfer (`LightningModule.on_after_batch_transfer`).

Always: uint8 images -> float32 in [0, 1]. In training, each switchable and drawn per window:

* temporal reversal (probability `reverse_p`): frames in reverse order; the poses re-expressed relative
  to the new first frame, `P'_t = inv(P_{T-1}) @ P_{T-1-t}`; relative poses inverted and reversed,
  `rel'_t = inv(rel_{T-2-t})`; `timestamps` and `frame_index` reversed with the frames (they keep naming
  the source frames);
* horizontal flip (probability `flip_p`): the image mirrored `u -> W-1-u` (pixel centres at integer
  coordinates) is the image of the scene mirrored by `S = diag(-1, 1, 1)` seen by a camera mirrored the
  same way, so every pose `T -> S4 T S4` with `S4 = diag(-1, 1, 1, 1)` (a proper rigid motion again) and
  the intrinsics `K -> F K S` with `F = [[-1, 0, W-1], [0, 1, 0], [0, 0, 1]]` (cx -> W-1-cx, skew negated);
* photometric jitter (`jitter`): brightness, contrast, saturation and hue factors drawn per window and
  applied identically to all its frames: kornia.enhance's `adjust_brightness`, `adjust_contrast`,
  `adjust_saturation` and `adjust_hue` in turn (equal to float rounding), computed in one pass (`photometric`)
  and, on the CPU, a few frames at a time so that the pass stays in the cache (5x faster than kornia's four
  passes over a batch at 256x384, `make bench`);
* gamma (`gamma` > 0): `x -> x ** g`, g log-uniform in [exp(-gamma), exp(gamma)] per window
  (kornia.enhance's `adjust_gamma`): the dark regions of real footage lifted or sunk, unlike the offsets above;
* sensor noise (`noise` > 0): Gaussian noise of a std drawn per window from [0, noise], new in every frame.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from kornia.enhance import adjust_gamma
from torch import nn

from dvo.errors import ConfigError
from dvo.geometry import inverse

UINT8_MAX = 255.0
CPU_CHUNK_PIXELS = 2**17  # pixels of the frames jittered together on the CPU (about 1.5 MB of float32 RGB)


def _where(mask: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Per-window select: mask (B,) bool; a, b (B, ...)."""
    return torch.where(mask.view(-1, *([1] * (a.dim() - 1))), a, b)


def photometric(images: torch.Tensor, brightness: torch.Tensor, contrast: torch.Tensor, saturation: torch.Tensor,
                hue: torch.Tensor) -> torch.Tensor:
    """Brightness offset, contrast factor, saturation factor and hue shift (radians) per frame, in that order,
    as kornia.enhance's `adjust_*` apply them (each result clamped to [0, 1]; saturation scaled and hue turned in
    HSV, the value kept), in one pass without an HSV image.

    Args:
        images: (N, 3, H, W) float RGB in [0, 1].
        brightness, contrast, saturation, hue: (N,) factors.
    Returns:
        (N, 3, H, W) float RGB in [0, 1].
    """
    def per_frame(factor: torch.Tensor) -> torch.Tensor:
        return factor.to(images.dtype).view(-1, 1, 1, 1)

    x = ((images + per_frame(brightness)).clamp(0, 1) * per_frame(contrast)).clamp(0, 1)
    value, low = x.amax(-3, keepdim=True), x.amin(-3, keepdim=True)
    chroma = value - low
    r, g, b = x.split(1, dim=-3)
    divisor = torch.where(chroma == 0, torch.ones_like(chroma), chroma)
    # hue in sextants [0, 6), from the sextant of the first maximal channel (kornia's tie rule), then turned
    sextant = torch.where((r >= g) & (r >= b), g - b, torch.where(g >= b, b - r + 2 * divisor, r - g + 4 * divisor))
    sextant = torch.remainder(sextant / divisor + per_frame(hue) * (3 / math.pi), 6.0)
    s = chroma / torch.where(value == 0, torch.ones_like(value), value + 1e-8)
    chroma = value * (s * per_frame(saturation)).clamp_(0, 1)
    # channel n of r, g, b (n = 5, 3, 1): value - chroma * clamp(min(k, 4 - k), 0, 1), k = (n + sextant) mod 6
    k = torch.remainder(sextant + torch.tensor([5.0, 3.0, 1.0], dtype=x.dtype, device=x.device).view(1, 3, 1, 1), 6.0)
    return value - chroma * torch.minimum(k, 4 - k).clamp_(0, 1)


def reverse_window(batch: dict[str, Any], mask: torch.Tensor) -> dict[str, Any]:
    """Reverse the windows where `mask` (B,) is True: images (B,T,...), poses (B,T,4,4), rel_poses (B,T-1,4,4)."""
    out = dict(batch)
    for key in ("images", "timestamps", "frame_index"):
        out[key] = _where(mask, batch[key].flip(1), batch[key])
    poses = batch["poses"]
    reversed_poses = inverse(poses[:, -1:]) @ poses.flip(1)
    out["poses"] = _where(mask, reversed_poses, poses)
    out["rel_poses"] = _where(mask, inverse(batch["rel_poses"].flip(1)), batch["rel_poses"])
    return out


def flip_window(batch: dict[str, Any], mask: torch.Tensor) -> dict[str, Any]:
    """Mirror the windows where `mask` (B,) is True: images (B,T,3,H,W), poses, rel_poses, intrinsics (B,3,3)."""
    out = dict(batch)
    images = batch["images"]
    W = images.shape[-1]
    out["images"] = _where(mask, images.flip(-1), images)
    S4 = torch.diag(torch.tensor([-1.0, 1.0, 1.0, 1.0], dtype=batch["poses"].dtype, device=images.device))
    for key in ("poses", "rel_poses"):
        out[key] = _where(mask, S4 @ batch[key] @ S4, batch[key])
    K = batch["intrinsics"]
    F = torch.tensor([[-1.0, 0.0, W - 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], dtype=K.dtype, device=K.device)
    out["intrinsics"] = _where(mask, F @ K @ S4[:3, :3].to(K.dtype), K)
    return out


class Augmentation(nn.Module):
    """Device-side batch augmentation; see the module docstring for the exact transforms.

    Args:
        flip_p: probability of a horizontal flip per window (0 disables).
        reverse_p: probability of temporal reversal per window (0 disables).
        jitter: photometric jitter on or off.
        brightness: additive brightness offset drawn from [-brightness, brightness].
        contrast: contrast factor drawn from [1 - contrast, 1 + contrast].
        saturation: saturation factor drawn from [1 - saturation, 1 + saturation].
        hue: hue shift drawn from [-hue, hue] (radians).
        gamma: log of the largest gamma factor (0 disables), see the module docstring.
        noise: the largest std of the sensor noise, intensities in [0, 1] (0 disables).
    """

    def __init__(self, flip_p: float = 0.5, reverse_p: float = 0.0, jitter: bool = True, brightness: float = 0.1,
                 contrast: float = 0.2, saturation: float = 0.2, hue: float = 0.05, gamma: float = 0.0,
                 noise: float = 0.0) -> None:
        super().__init__()
        for name, value, top in (("flip_p", flip_p, 1.0), ("reverse_p", reverse_p, 1.0),
                                 ("brightness", brightness, math.inf), ("contrast", contrast, 1.0),
                                 ("saturation", saturation, 1.0), ("hue", hue, math.pi), ("gamma", gamma, 2.0),
                                 ("noise", noise, 1.0)):
            if not 0 <= value <= top:
                raise ConfigError(f"augmentation {name} must be in [0, {top}], got {value}")
        self.flip_p, self.reverse_p, self.jitter = flip_p, reverse_p, jitter
        self.brightness, self.contrast, self.saturation, self.hue = brightness, contrast, saturation, hue
        self.gamma, self.noise = gamma, noise

    def _jitter(self, images: torch.Tensor) -> torch.Tensor:
        """(B, T, 3, H, W) float -> same, one set of factors per window."""
        B, T = images.shape[:2]

        def draw(spread: float, centre: float) -> torch.Tensor:
            return (centre + spread * (2 * torch.rand(B, device=images.device) - 1)).repeat_interleave(T)

        factors = [draw(self.brightness, 0.0), draw(self.contrast, 1.0), draw(self.saturation, 1.0),
                   draw(self.hue, 0.0)]
        x = images.flatten(0, 1)
        n = max(1, CPU_CHUNK_PIXELS // (x.shape[-2] * x.shape[-1])) if x.device.type == "cpu" else len(x)
        parts = zip(x.split(n), *(f.split(n) for f in factors), strict=True)
        x = torch.cat([photometric(*part) for part in parts])
        if self.gamma > 0:
            x = adjust_gamma(x, torch.exp(draw(self.gamma, 0.0)).to(x.dtype))
        if self.noise > 0:
            spread = draw(self.noise / 2, self.noise / 2).to(x.dtype).view(-1, 1, 1, 1)
            x = (x + spread * torch.randn_like(x)).clamp(0, 1)
        return x.view_as(images)

    def forward(self, batch: dict[str, Any], train: bool = True) -> dict[str, Any]:
        """Augment a collated batch of windows (docs/architecture.md); `train=False` only converts images."""
        out = dict(batch)
        if out["images"].dtype == torch.uint8:
            out["images"] = out["images"].float() / UINT8_MAX
        if not train:
            return out
        B = out["images"].shape[0]
        device = out["images"].device
        if self.reverse_p > 0:
            out = reverse_window(out, torch.rand(B, device=device) < self.reverse_p)
        if self.flip_p > 0:
            out = flip_window(out, torch.rand(B, device=device) < self.flip_p)
        if self.jitter:
            out["images"] = self._jitter(out["images"])
        return out
