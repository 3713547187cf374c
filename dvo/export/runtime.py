"""The deployment driver: run an exported window step over a frame stream, with numpy.

    from dvo.export import run_exported
    T_w_c = run_exported("vo.onnx", frames)    # (N, 3, H, W) uint8 RGB -> (N, 4, 4) float64, frame 0 the origin

An ONNX file needs numpy and onnxruntime, a `.pt2` file numpy and torch; neither needs Lightning or the rest
of dvo (this module imports only `dvo.errors` and `dvo.export.metadata`, both standard library).
`ExportedStream` chains the windows exactly as `dvo.model.streaming.StreamingVO` does with its default stride
T - 1 (the stride `dvo predict-seq` runs), so the poses are those of `dvo predict-seq`:

    window k covers frames a = k (T - 1) .. a + T - 1;   T_w_f = T_w_a @ P_{a,f}   for its frames not emitted yet

and after the last frame `flush()` runs one more window over the last T frames for the frames after the last
full window. Poses are composed in float32, as `StreamingVO` composes them.
"""

from __future__ import annotations

import zipfile
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dvo.errors import ConfigError, DataError
from dvo.export.metadata import INPUT_NAME, METADATA_FILE, METADATA_KEY, ExportMetadata

Program = Callable[[np.ndarray], np.ndarray]  # (T, 3, H, W) uint8 -> (T, 4, 4) float32


def _load_onnx(path: Path, providers: Sequence[str] | None, threads: int | None) -> tuple[ExportMetadata, Program]:
    try:
        import onnxruntime as ort
    except ImportError:
        raise ConfigError(f"{path}: running an ONNX export needs onnxruntime (pip install onnxruntime)") from None
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads or 0  # 0: onnxruntime's default, one per physical core
    try:
        session = ort.InferenceSession(str(path), options, providers=list(providers or ["CPUExecutionProvider"]))
    except Exception as err:  # onnxruntime raises its own types for files that are not ONNX models
        raise DataError(f"{path}: not a readable ONNX model ({' '.join(str(err).split())[:200]})") from None
    metadata = ExportMetadata.from_json(session.get_modelmeta().custom_metadata_map.get(METADATA_KEY), path)
    return metadata, lambda frames: session.run(None, {INPUT_NAME: frames})[0]


def _load_torch_export(path: Path) -> tuple[ExportMetadata, Program]:
    import torch

    extra = {METADATA_FILE: ""}
    try:
        module = torch.export.load(path, extra_files=extra).module()
    except Exception as err:  # torch raises several types for archives it cannot read
        raise DataError(f"{path}: not a readable torch.export archive ({' '.join(str(err).split())[:200]})") from None
    metadata = ExportMetadata.from_json(extra[METADATA_FILE], path)

    def run(frames: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return module(torch.from_numpy(frames)).numpy()

    return metadata, run


@dataclass
class ExportedProgram:
    """An exported window step, loaded: `program(frames)` maps (T, 3, H, W) uint8 to (T, 4, 4) float32 poses
    relative to the window's first frame. `metadata` is the file's record (image size, window, mode, ...)."""

    path: Path
    metadata: ExportMetadata
    _run: Program

    def check_frame(self, frame: np.ndarray, index: int) -> None:
        """Raise DataError unless `frame` is a (3, H, W) uint8 array of the exported size; `index` names it."""
        H, W = self.metadata.image_size
        shape, dtype = tuple(np.shape(frame)), getattr(frame, "dtype", None)
        if shape != (3, H, W) or dtype != np.uint8:
            raise DataError(f"frame {index}: {shape} {dtype}, but {self.path.name} takes (3, {H}, {W}) uint8 RGB "
                            f"frames (exported at {H}x{W}: resize the frames, or export at their size)")

    def __call__(self, frames: np.ndarray) -> np.ndarray:
        """(T, 3, H, W) uint8 -> (T, 4, 4) float32."""
        if len(frames) != self.metadata.window:
            raise DataError(f"{self.path.name} takes windows of {self.metadata.window} frames, got {len(frames)}")
        for i, frame in enumerate(frames):
            self.check_frame(frame, i)
        return self._run(np.ascontiguousarray(frames))


def load_exported(path: str | Path, providers: Sequence[str] | None = None,
                  threads: int | None = None) -> ExportedProgram:
    """Load a file of `dvo export` (the format is read from the file: a .pt2 archive is a zip file).

    Args:
        path: the .pt2 or .onnx file.
        providers: onnxruntime execution providers of an ONNX file (default: the CPU).
        threads: onnxruntime's intra-op threads of an ONNX file (default: one per physical core); a .pt2
            program runs on torch's threads (`torch.set_num_threads`).

    Raises:
        DataError: the file is missing, unreadable, not a dvo export, or of an unknown format version.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: exported program not found")
    metadata, run = _load_torch_export(path) if zipfile.is_zipfile(path) else _load_onnx(path, providers, threads)
    return ExportedProgram(path, metadata, run)


class ExportedStream:
    """World poses T_w_c of a frame stream from an exported window step, frame 0 at the origin.

    The carried state: the last T frames (the window being filled; its first frame is the previous window's
    last) and the world poses of the last T frames. Memory stays constant however long the stream.
    """

    def __init__(self, program: ExportedProgram) -> None:
        self.program, self.window = program, program.metadata.window
        self.reset()

    def reset(self) -> None:
        """Forget the stream."""
        self._frames: deque[np.ndarray] = deque(maxlen=self.window)  # the last T frames
        self._count = 0  # frames pushed
        self._emitted = 0  # frames whose pose was returned
        self._start = 0  # first frame of the next window
        self._T_w = np.tile(np.eye(4, dtype=np.float32), (self.window, 1, 1))  # pose of frame f at f % T

    def push(self, frame: np.ndarray) -> np.ndarray | None:
        """Add a (3, H, W) uint8 frame; returns the (n, 4, 4) float32 world poses that became final, or None."""
        self.program.check_frame(frame, self._count)
        self._frames.append(np.array(frame))  # a copy: a camera may reuse its buffer
        self._count += 1
        if self._count == self._start + self.window:
            poses = self._run_window(self._start)
            self._start += self.window - 1
            return poses
        return None

    def flush(self) -> np.ndarray | None:
        """Poses of the frames after the last full window, (n, 4, 4), or None if none are left.

        Raises:
            DataError: the stream has 2 .. T-1 frames, fewer than one window of the program.
        """
        if self._emitted == self._count:
            return None
        if self._count == 1:
            self._emitted = 1
            return self._T_w[:1].copy()
        if self._count < self.window:
            raise DataError(f"{self._count} frames are fewer than the window of {self.window} frames of "
                            f"{self.program.path.name} (export with --seq-len {self._count} for so short a stream)")
        return self._run_window(self._count - self.window)

    def _run_window(self, a: int) -> np.ndarray:
        """Run the window of the last T frames, which starts at frame a; emit its frames not emitted yet."""
        P = self.program(np.stack(self._frames))  # (T, 4, 4): P_{a,f}
        new = np.arange(self._emitted, a + self.window)
        T_w = self._T_w[a % self.window] @ P[new - a]
        self._T_w[new % self.window] = T_w
        self._emitted = a + self.window
        return T_w


def run_exported(path: str | Path, frames: Iterable[np.ndarray], providers: Sequence[str] | None = None) -> np.ndarray:
    """World poses of a whole sequence from a file of `dvo export`.

    Args:
        path: the .pt2 or .onnx file.
        frames: (N, 3, H, W) uint8 RGB at the exported size, or an iterable of (3, H, W) frames.
        providers: onnxruntime execution providers of an ONNX file (default: the CPU).

    Returns:
        (N, 4, 4) float64 camera-to-world poses, frame 0 the identity.
    """
    stream = ExportedStream(load_exported(path, providers))
    pushed = [stream.push(frame) for frame in frames]
    pushed.append(stream.flush())
    poses = [p for p in pushed if p is not None]
    return np.concatenate(poses).astype(np.float64) if poses else np.zeros((0, 4, 4))
