"""Pictures of what the network attends to: temporal attention over memory slots, channel attention, and the
paper's salience maps (Section 4.5, "Attention Visualization").

* `AttentionRecorder` is a `StreamingVO` `on_window` hook that keeps, for every frame of a stream, the
  temporal attention alpha over the memory slots, the channel attention beta and which frame each slot holds
  (an `AttentionRecord`, saved as `.npz` by `dvo predict-seq --save-attention`).
* `temporal_figure` draws alpha per frame against the frames the slots hold; `channel_figure` draws beta of
  one frame (slots x channels).
* `salience` computes `s(x, y) = max_c |d (1/6 sum_i p_i) / d I_c(x, y)|`, the gradient of the mean of the
  6-element absolute pose vector of one frame of a window with respect to every input image, maxed over
  the colour channels; `salience_figure` shows the maps over the window's frames.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from matplotlib.figure import Figure

from dvo import plots
from dvo.atomic import replacing
from dvo.errors import ConfigError, DataError
from dvo.model.memory import EMPTY
from dvo.model.network import AdaptiveMemoryVO, VOOutput

plt = plots.plt  # the Agg-backed pyplot of dvo.plots
NO_ATTENTION = np.nan  # alpha and beta of frames no window refines (frame 0)


@dataclass
class AttentionRecord:
    """Attention of every frame of a sequence (N frames, S memory slots, C channels).

    Attributes:
        alpha: (N, S) float32 temporal attention of the step that gives frame f's pose; nan for frame 0.
        beta: (N, S, C) float32 channel attention of that step; nan for frame 0.
        slot_frame: (N, S) int64 sequence frame whose hidden state each slot holds, -1 for an empty slot.
    """

    alpha: np.ndarray
    beta: np.ndarray
    slot_frame: np.ndarray

    def save(self, path: str | Path) -> Path:
        with replacing(path) as tmp:
            np.savez_compressed(tmp, alpha=self.alpha, beta=self.beta, slot_frame=self.slot_frame)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> AttentionRecord:
        path = Path(path)
        if not path.is_file():
            raise DataError(f"{path}: attention file not found")
        with np.load(path) as data:
            missing = sorted({"alpha", "beta", "slot_frame"} - set(data.files))
            if missing:
                raise DataError(f"{path}: not an attention file, it lacks {missing}")
            return cls(data["alpha"], data["beta"], data["slot_frame"])


class AttentionRecorder:
    """`StreamingVO(on_window=...)` hook filling an `AttentionRecord` of a stream of `frames` frames.

    Frame f = a + t of a window starting at frame a takes the attention of the window's step t - 1, the step
    whose Refining gives `P_{a,f}`; slot s holding step k of the window holds frame a + k + 1.
    """

    def __init__(self, frames: int) -> None:
        self.frames = frames
        self._record: AttentionRecord | None = None

    def __call__(self, start: int, new: range, out: VOOutput) -> None:
        if out.alpha is None or out.beta is None or out.slot_frame is None:
            raise ConfigError("the network has no attention to record (mode 'tracking')")
        if self._record is None:
            S, C = out.beta.shape[-2:]
            self._record = AttentionRecord(np.full((self.frames, S), NO_ATTENTION, np.float32),
                                           np.full((self.frames, S, C), NO_ATTENTION, np.float32),
                                           np.full((self.frames, S), EMPTY, np.int64))
        frames = np.array([f for f in new if f > start])
        if not len(frames):
            return
        steps = torch.from_numpy(frames - start - 1)
        slot = out.slot_frame[0].cpu()
        self._record.alpha[frames] = out.alpha[0, steps].float().cpu().numpy()
        self._record.beta[frames] = out.beta[0, steps].float().cpu().numpy()
        self._record.slot_frame[frames] = torch.where(slot >= 0, slot + start + 1, EMPTY).numpy()

    @property
    def record(self) -> AttentionRecord:
        if self._record is None:
            raise DataError("no window was run: the stream is shorter than 2 frames")
        return self._record


def temporal_figure(record: AttentionRecord, frames: range | None = None, title: str = "") -> Figure:
    """alpha of each frame (x) over the frames its memory slots hold (y), colour = weight.

    Args:
        record: the sequence's attention.
        frames: which frames to draw (default all).
        title: figure title.
    """
    frames = range(len(record.alpha)) if frames is None else frames
    index = np.asarray(frames)
    x = np.repeat(index, record.alpha.shape[1])
    y = record.slot_frame[index].ravel()
    weight = record.alpha[index].ravel()
    filled = (y != EMPTY) & np.isfinite(weight)
    fig, ax = plt.subplots(figsize=(7, 5))
    points = ax.scatter(x[filled], y[filled], c=weight[filled], cmap="viridis", s=12, marker="s")
    ax.plot(index, index, "k:", linewidth=0.8, label="current frame")
    fig.colorbar(points, ax=ax, label="temporal attention alpha")
    ax.set_xlabel("frame")
    ax.set_ylabel("frame held by the memory slot")
    ax.legend(loc="upper left")
    ax.set_title(title or "Temporal attention over the memory")
    fig.tight_layout()
    return fig


def channel_figure(record: AttentionRecord, frame: int, title: str = "") -> Figure:
    """beta of `frame`: one row per filled memory slot (labelled with the frame it holds), one column per channel."""
    if not 0 <= frame < len(record.beta) or not np.isfinite(record.alpha[frame]).any():
        raise ConfigError(f"frame {frame} has no attention (frames 1..{len(record.beta) - 1} have)")
    filled = record.slot_frame[frame] != EMPTY
    beta = record.beta[frame][filled]
    fig, ax = plt.subplots(figsize=(10, 0.4 * len(beta) + 1.5))
    image = ax.imshow(beta, aspect="auto", cmap="magma", interpolation="nearest")
    ax.set_yticks(range(len(beta)), [f"frame {f}" for f in record.slot_frame[frame][filled]])
    ax.set_xlabel("channel j")
    fig.colorbar(image, ax=ax, label="channel attention beta")
    ax.set_title(title or f"Channel attention of frame {frame}")
    fig.tight_layout()
    return fig


def salience(network: AdaptiveMemoryVO, frames: torch.Tensor, step: int | None = None) -> torch.Tensor:
    """Salience maps of one window for the absolute pose of frame `step`.

    Args:
        network: the network (put in eval mode; the memory selection uses its own predictions).
        frames: (T, 3, H, W) in [0, 1], one window.
        step: t in 1 .. T-1, the frame whose pose `P_{0,t}` is explained; default T // 2 + 1 (past,
            current and future frames, as the paper's Fig. 7).

    Returns:
        (T, H, W) `max_c |d mean(P_{0,t}) / d I_c|` for each frame of the window.
    """
    T = frames.shape[0]
    if frames.dim() != 4 or frames.shape[1] != 3 or T < 2:
        raise ValueError(f"frames must have shape (T >= 2, 3, H, W), got {tuple(frames.shape)}")
    step = T // 2 + 1 if step is None else step
    if not 1 <= step <= T - 1:
        raise ConfigError(f"step must lie in 1 .. {T - 1}, got {step}")
    network.eval()
    images = frames.detach().clone()[None].requires_grad_(True)
    with torch.enable_grad():
        out = network(images)
        out.abs_vec[0, step - 1].mean().backward()
    assert images.grad is not None  # the poses depend on the frames
    return images.grad[0].abs().amax(dim=1)


def salience_figure(frames: torch.Tensor, maps: torch.Tensor, step: int | None = None, title: str = "") -> Figure:
    """The frames of a window (top) and their salience maps (bottom).

    Args:
        frames: (T, 3, H, W) in [0, 1].
        maps: (T, H, W) from `salience`.
        step: the explained frame, marked in the titles.
        title: figure title.
    """
    T = frames.shape[0]
    fig, axes = plt.subplots(2, T, figsize=(1.8 * T, 2.4), squeeze=False)
    scale = float(maps.max()) or 1.0
    for i in range(T):
        axes[0, i].imshow(frames[i].permute(1, 2, 0).clamp(0, 1).cpu().numpy())
        axes[1, i].imshow((maps[i] / scale).cpu().numpy(), cmap="hot", vmin=0, vmax=1)
        axes[0, i].set_title(f"{i}{' *' if i == step else ''}", fontsize=8)
        for ax in axes[:, i]:
            ax.set_axis_off()
    fig.suptitle(title or "Salience of the pose of frame *")
    fig.tight_layout()
    return fig


def write_pictures(folder: str | Path, record: AttentionRecord, network: AdaptiveMemoryVO, window: torch.Tensor,
                   prefix: str = "") -> dict[str, Path]:
    """`temporal.png`, `channel.png` (the middle frame of the record) and `salience.png` (of `window`,
    (T, 3, H, W) in [0, 1]) in `folder`, file names prefixed with `prefix`; returns name -> path."""
    folder = Path(folder)
    middle = len(record.alpha) // 2
    maps = salience(network, window)
    step = window.shape[0] // 2 + 1
    return {
        "temporal": plots.save(temporal_figure(record), folder / f"{prefix}temporal.png"),
        "channel": plots.save(channel_figure(record, middle), folder / f"{prefix}channel.png"),
        "salience": plots.save(salience_figure(window, maps, step), folder / f"{prefix}salience.png"),
    }
