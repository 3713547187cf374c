"""Streaming inference: windows of T frames slide over a stream with constant memory and per-frame cost.

Chaining (docs/model.md). Window k covers frames [k s, k s + T - 1] with stride s (default T - 1:
consecutive windows share one frame). The network gives the window's poses relative to its first frame
a = k s; they are anchored at the world pose already emitted for frame a:

    T_w_f = T_w_a @ P_{a,f}      for the frames f of the window not emitted before.

Frame 0 is the world origin. Each window emits its last s frames (the first window all T). With
s = T - 1 every pair of frames belongs to exactly one window and each frame costs one Tracking and one
Refining step; smaller strides give each window more overlap with the previous one and cost (T-1)/s steps
per frame (s = 1 emits one pose per frame, with a fresh window for each). However windows overlap, each
pair is encoded once: the encoder features X_t of the last T-1 pairs live in a ring buffer.
`flush()` ends the stream: frames after the last full window get a final window over the last T frames
(all of them if fewer), anchored the same way. `on_window(start, new, out)`, when given, sees each window's
`VOOutput` (attention, memory slots) with its first frame and the frames it emits.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import torch

from dvo.errors import ConfigError
from dvo.model.network import AdaptiveMemoryVO, VOOutput

WindowHook = Callable[[int, range, VOOutput], None]  # (first frame a, frames emitted, the window's output)


class StreamingVO:
    """Absolute poses T_w_c of a frame stream, frame 0 at the origin.

    Args:
        model: the network (run in eval mode, without gradients; the selection uses its predictions).
        window: T, frames per window (>= 2).
        stride: s in 1 .. T-1, frames between window starts; None gives T-1.
        on_window: called after each window with its first frame a, the range of frames it emits and its
            `VOOutput` (batch of one; step t-1 of the window is frame a + t).
        thresholds: (theta_rot, theta_trans) of the memory selection for this stream (its dataset's);
            None takes the network's own.
    """

    def __init__(self, model: AdaptiveMemoryVO, window: int = 11, stride: int | None = None,
                 on_window: WindowHook | None = None, thresholds: tuple[float, float] | None = None) -> None:
        stride = window - 1 if stride is None else stride
        if window < 2 or not 1 <= stride <= window - 1:
            raise ConfigError(f"need window >= 2 and 1 <= stride <= window - 1, got {window}, {stride}")
        self.model, self.window, self.stride = model.eval(), window, stride
        self.on_window, self.thresholds = on_window, thresholds
        self.reset()

    def reset(self) -> None:
        """Forget the stream."""
        self._frames = 0  # frames pushed
        self._emitted = 0  # frames whose pose was returned
        self._start = 0  # first frame of the next window
        self._previous: torch.Tensor | None = None  # the last frame, for the next pair
        self._X: torch.Tensor | None = None  # (T-1, C, h, w) ring: pair p (frames p-1, p) at (p-1) % (T-1)
        self._T_w = torch.eye(4).repeat(self.window, 1, 1)  # (T, 4, 4) ring: pose of frame f at f % T

    @property
    def cache_nbytes(self) -> int:
        """Bytes held for the stream (features ring, poses ring, last frame): constant after the first window."""
        tensors = [t for t in (self._X, self._T_w, self._previous) if t is not None]
        return sum(t.numel() * t.element_size() for t in tensors)

    @torch.no_grad()
    def push(self, frame: torch.Tensor) -> torch.Tensor | None:
        """Add a frame.

        Args:
            frame: (3, H, W) in [0, 1].

        Returns:
            (n, 4, 4) world poses of the frames that became final (in frame order), or None.
        """
        device = next(self.model.parameters()).device
        frame = frame.to(device)
        if self._previous is not None:
            X_t = self.model.encoder(torch.cat([self._previous, frame])[None])[0]
            if self._X is None:
                self._X = X_t.new_empty(self.window - 1, *X_t.shape)
            self._X[(self._frames - 1) % (self.window - 1)] = X_t
        self._previous = frame
        self._frames += 1
        if self._frames == self._start + self.window:
            poses = self._run_window(self._start, self.window)
            self._start += self.stride
            return poses
        return None

    @torch.no_grad()
    def flush(self) -> torch.Tensor | None:
        """Poses of the frames after the last full window, (n, 4, 4), or None if none are left."""
        if self._emitted == self._frames:
            return None
        if self._frames == 1:
            self._emitted = 1
            return self._T_w[:1].clone()
        length = min(self.window, self._frames)
        return self._run_window(self._frames - length, length)

    def run(self, frames: Iterable[torch.Tensor]) -> torch.Tensor:
        """Poses of a whole sequence: (N, 3, H, W) or an iterable of (3, H, W) -> (N, 4, 4)."""
        self.reset()
        out = [self.push(frame) for frame in frames]
        out.append(self.flush())
        return torch.cat([p for p in out if p is not None])

    def _run_window(self, a: int, length: int) -> torch.Tensor:
        """Run the window of `length` frames starting at frame a; emit its frames not emitted yet."""
        steps = torch.arange(a, a + length - 1) % (self.window - 1)  # ring slots of pairs a+1 .. a+length-1
        assert self._X is not None  # a window runs once a pair was pushed
        out = self.model.forward_features(self._X[steps][None], thresholds=self.thresholds)
        T_w_a = self._T_w[a % self.window].to(out.abs_poses.device)
        new = torch.arange(self._emitted, a + length)
        with torch.autocast(device_type=T_w_a.device.type, enabled=False):  # composed in float32 under bf16-mixed
            T_w = (T_w_a @ out.abs_poses[0, new - a].float()).cpu()
        self._T_w[new % self.window] = T_w
        if self.on_window is not None:
            self.on_window(a, range(self._emitted, a + length), out)
        self._emitted = a + length
        return T_w
