"""Exported programs as `dvo predict-seq` networks: `dvo predict-seq --ckpt PROGRAM.onnx|.pt2`.

`LoadedProgram` has the interface of `dvo.inference.LoadedNetwork` that prediction uses (`module`, `camera`,
`framing`, `reader`), so `dvo.inference.predict_reader` and every caller of it (`dvo predict-seq`, the
real-footage figures of `dvo.real_footage`) run a program as they run a checkpoint's network: the same
readers, chunks, progress bar and files. The program holds the weights, the target statistics and the memory
thresholds; its record (`ExportMetadata`) gives the window, the frame size and the network's camera, so no
run configuration and, for ONNX, no torch model code is read. `ProgramStream` is `StreamingVO`'s push/flush
over `dvo.export.runtime.ExportedStream`, which chains the windows as `StreamingVO` does at stride T - 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch

from dvo.data.camera import Camera
from dvo.data.sequence import Sequence, SequenceReader
from dvo.errors import ConfigError
from dvo.export.runtime import ExportedProgram, ExportedStream, load_exported

PROGRAM_SUFFIXES = (".onnx", ".pt2")  # files of `dvo export`; anything else is a checkpoint or weights file
PIXEL_MAX = 255.0


def is_program(path: str | Path) -> bool:
    """Whether `path` names a file of `dvo export` (by its suffix)."""
    return Path(path).suffix in PROGRAM_SUFFIXES


class ProgramStream:
    """World poses of a frame stream from an exported program, with `StreamingVO`'s interface.

    Args:
        program: the loaded program.
        window: T asked for (`--seq-len`), None for the program's; any other than the program's is refused.
        attention: whether the attention is to be recorded; a program outputs poses only, so it is refused.

    Raises:
        ConfigError: a window other than the program's, or attention asked for.
    """

    def __init__(self, program: ExportedProgram, window: int | None = None, attention: bool = False) -> None:
        T = program.metadata.window
        if window is not None and window != T:
            raise ConfigError(f"--seq-len {window}: {program.path.name} runs windows of {T} frames (export it again "
                              f"with --seq-len {window})")
        if attention:
            raise ConfigError(f"--save-attention: {program.path.name} outputs poses only; record the attention with "
                              "the checkpoint it was exported from")
        self.stream = ExportedStream(program)

    def push(self, frame: torch.Tensor) -> torch.Tensor | None:
        """Add a (3, H, W) frame in [0, 1] (a uint8 frame / 255, as `predict_reader` gives it); returns the
        (n, 4, 4) float32 world poses that became final, or None."""
        pixels = frame.cpu().mul(PIXEL_MAX).round().to(torch.uint8).numpy()  # the uint8 frame back, exactly
        poses = self.stream.push(pixels)
        return None if poses is None else torch.from_numpy(poses)

    def flush(self) -> torch.Tensor | None:
        """Poses of the frames after the last full window, (n, 4, 4), or None."""
        poses = self.stream.flush()
        return None if poses is None else torch.from_numpy(poses)


@dataclass
class LoadedProgram:
    """An exported program ready to predict, as `LoadedNetwork` is a checkpoint's network.

    Attributes:
        module: the program (`ExportedProgram`: window step and record).
        camera: the camera of the frames it takes (its record's, at its size), None when it has none.
    """

    module: ExportedProgram
    camera: Camera | None

    def framing(self, size: tuple[int, int] | None = None,
                to_camera: bool = True) -> tuple[tuple[int, int] | None, Camera | None]:
        """(size, camera) of the `SequenceReader`s that feed it: its camera when it has one and `to_camera`, else
        frames resized to its size; `size` must be that size (a program's shapes are fixed).

        Raises:
            ConfigError: `size` differs from the program's.
        """
        exported = self.module.metadata.image_size
        if size is not None and tuple(size) != exported:
            raise ConfigError(f"--size {size[0]}x{size[1]}: {self.module.path.name} takes frames of "
                              f"{exported[0]}x{exported[1]} (export it again with --size)")
        if self.camera is None or not to_camera:
            return exported, None
        return None, self.camera

    def reader(self, sequence: Sequence) -> SequenceReader:
        """The sequence's frames as the program takes them (`framing`)."""
        size, camera = self.framing()
        return SequenceReader(sequence, size, camera=camera)


def load_program(path: str | Path, config: Path | None = None, device: str | None = None) -> LoadedProgram:
    """A file of `dvo export` for prediction, with the camera of its record.

    Raises:
        ConfigError: a `config` (the program holds what it needs) or a device other than the CPU.
        DataError: the file is missing, unreadable or not a dvo export.
    """
    if config is not None:
        raise ConfigError(f"{path}: an exported program holds its weights, statistics and camera; --config is for "
                          "checkpoints of `dvo fit`")
    if device not in (None, "cpu"):
        raise ConfigError(f"--device {device}: an exported program runs on the CPU here")
    program = load_exported(path, threads=torch.get_num_threads())
    camera = None if program.metadata.camera is None else Camera.from_dict(program.metadata.camera)
    return LoadedProgram(program, camera)
