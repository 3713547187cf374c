"""The exported step of the streaming network and the two writers (`torch.export` .pt2, ONNX).

What one step is. `StreamingVO` (its default stride T - 1, as `dvo predict-seq` runs it) cannot be cut into
a per-frame recurrence with the same poses: each window restarts Tracking's ConvLSTM from a zero state,
builds the memory of Remembering from all of its T - 1 hidden states (past and future views of the window,
the paper's Fig. 3b) before Refining runs, and Refining restarts at the window's first step. The pose of a
frame therefore depends on frames after it, up to the end of its window, and nothing computed for one
window carries into the next except the world pose of the frame they share. So the step is the window:

    P_{a,a+i} = WindowStep(I_a .. I_{a+T-1}),   i = 0 .. T-1   (frames uint8 in, poses in metres out)

With stride T - 1 consecutive windows share a frame but no pair, so every pair is encoded exactly once, as
in `StreamingVO`: the program does the same work per frame, only all of a window's at its last frame (when
`StreamingVO` emits that window's poses too). The state carried between steps is the window's last frame
and its world pose; the driver (`dvo.export.runtime`) anchors each window there, as `StreamingVO` does.
"""

from __future__ import annotations

import io
import logging
from collections.abc import Callable
from enum import Enum
from pathlib import Path

import torch
from torch import nn

from dvo.atomic import replacing
from dvo.export.metadata import INPUT_NAME, METADATA_FILE, METADATA_KEY, OUTPUT_NAME, ExportMetadata
from dvo.model.network import AdaptiveMemoryVO

PIXEL_MAX = 255.0
ONNX_OPSET = 18
ONNX_REGISTRY_LOGGER = "torch.onnx._internal.exporter._registration"  # warns of every torchvision op it skips


class ExportFormat(str, Enum):
    """The file formats of `dvo export`, each with its file suffix."""

    TORCH_EXPORT = "torch-export"
    ONNX = "onnx"

    @property
    def suffix(self) -> str:
        return ".pt2" if self is ExportFormat.TORCH_EXPORT else ".onnx"


class WindowStep(nn.Module):
    """One window of `StreamingVO` as a function of its frames, for export.

    Args:
        network: the trained network (its `PoseStats` buffers map the heads' outputs to metres).
        thresholds: (theta_rot rad, theta_trans m) of the memory selection.
        autocast: the lower precision the network runs in (`torch.autocast` on the CPU: convolutions and
            matrix products in it, the SE(3) maps in float32 as in mixed-precision training), None for float32.
    """

    def __init__(self, network: AdaptiveMemoryVO, thresholds: tuple[float, float],
                 autocast: torch.dtype | None = None) -> None:
        super().__init__()
        self.network = network
        self.thresholds = thresholds
        self.autocast = autocast
        self.eval()

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        """Poses of a window relative to its first frame.

        Args:
            frames: (T, 3, H, W) uint8 RGB frames I_a .. I_{a+T-1}.

        Returns:
            (T, 4, 4) float32 P_{a,a+i}; P_{a,a} = I.
        """
        images = frames.float() / PIXEL_MAX
        with torch.autocast("cpu", dtype=self.autocast or torch.bfloat16, enabled=self.autocast is not None):
            X = self.network.encoder(torch.cat([images[:-1], images[1:]], 1))  # (T-1, C, h, w), X_t = F(I_{t-1}, I_t)
            return self.network.forward_features(X[None], thresholds=self.thresholds).abs_poses[0].float()


def _write_torch_export(step: WindowStep, example: torch.Tensor, metadata: ExportMetadata, path: Path) -> None:
    with torch.no_grad():
        program = torch.export.export(step, (example,))
    buffer = io.BytesIO()  # torch's archive writer loses a failed write's errno, and aborts the process on it
    torch.export.save(program, buffer, extra_files={METADATA_FILE: metadata.to_json()})
    path.write_bytes(buffer.getbuffer())


def _write_onnx(step: WindowStep, example: torch.Tensor, metadata: ExportMetadata, path: Path) -> None:
    logging.getLogger(ONNX_REGISTRY_LOGGER).setLevel(logging.ERROR)  # torchvision is not needed here
    program = torch.onnx.export(step, (example,), dynamo=True, opset_version=ONNX_OPSET, input_names=[INPUT_NAME],
                                output_names=[OUTPUT_NAME], verbose=False)
    assert program is not None  # the dynamo exporter always returns its program
    program.model.metadata_props[METADATA_KEY] = metadata.to_json()
    program.save(path)


WRITERS: dict[ExportFormat, Callable[[WindowStep, torch.Tensor, ExportMetadata, Path], None]] = {
    ExportFormat.TORCH_EXPORT: _write_torch_export,
    ExportFormat.ONNX: _write_onnx,
}


def write_program(step: WindowStep, metadata: ExportMetadata, path: str | Path, fmt: ExportFormat) -> Path:
    """Export `step` for frames of `metadata.input_shape` with `metadata` inside, atomically (a killed export
    leaves no partial file at `path`)."""
    example = torch.zeros(metadata.input_shape, dtype=torch.uint8)
    with replacing(path) as tmp:
        WRITERS[fmt](step, example, metadata, tmp)
    return Path(path)
