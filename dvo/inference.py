"""Inference from checkpoints of `dvo fit` and weights files: the module rebuilt, whole sequences streamed through it.

`load_network` rebuilds the network from the run's `config.yaml` beside `checkpoints/` (or a given config), or
from the configuration a weights file of `dvo weights pack` holds (`dvo.weights`: no run folder needed), and
loads its weights with `weights_only=True`; with it comes the network's camera (`trained_camera`).
`predict_reader` reads the frames of a sequence in chunks (`SequenceReader.frames`, or a video's) and streams
them through `StreamingVO`, so memory stays flat however long the sequence; sequences without ground truth
(KITTI 11-21) work alike. `write_prediction` writes `<seq>.txt`
(KITTI: one pose per frame; TUM: the frames' timestamps), `<seq>.json` (frames, seconds, frames/s, resident
memory every `RSS_EVERY` frames) and, with the attention recorded, `<seq>_attention.npz` (`dvo.attention`);
`write_footage_prediction` writes a user's footage as `trajectory.txt`, `.json` and a top view `.png`.
`dvo predict-seq` (`dvo.cli.predict_seq`), `dvo export` and `dvo report` use them.
"""

from __future__ import annotations

import copy
import inspect
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import lightning as L
import torch
from jsonargparse import ArgumentParser
from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, Task, TextColumn, TimeElapsedColumn
from rich.text import Text

from dvo.attention import AttentionRecorder
from dvo.checkpoint import is_weights_file, load_foreign_checkpoint
from dvo.data.camera import Camera
from dvo.data.footage import FOOTAGE_FORMAT, FOOTAGE_PLANE
from dvo.data.sequence import FrameSource, Sequence, SequenceReader
from dvo.errors import ConfigError, DataError
from dvo.export.predict import ProgramStream
from dvo.export.runtime import ExportedProgram
from dvo.jsonfile import write_json
from dvo.lit.vo_module import VOModule
from dvo.model.streaming import StreamingVO
from dvo.names import inside
from dvo.trajectory import Trajectory, write_trajectory
from dvo.yamlfile import read_mapping

CHUNK = 100  # frames read at a time
RSS_EVERY = 500  # frames between resident-memory samples in <seq>.json
CONFIG_NAME = "config.yaml"  # written by `dvo fit` into the run directory
PIXEL_MAX = 255.0


def run_config(ckpt: Path, config: Path | None = None) -> dict[str, Any]:
    """The run configuration of a checkpoint: `config`, else `<run>/config.yaml` of `<run>/checkpoints/x.ckpt`.

    A preset composed of parts (`model: model/demo.yaml`, as those in conf/) has its parts read in, each
    relative to the preset, as `dvo fit --config` reads them.
    """
    path = config or ckpt.parent.parent / CONFIG_NAME
    if not path.is_file():
        raise DataError(f"{path}: the run configuration of {ckpt} is missing (pass --config)")
    raw = {key: _part(path, key, value) for key, value in read_mapping(path).items()}
    if "model" not in raw:
        raise DataError(f"{path}: no `model` section, not a `dvo fit` configuration")
    return raw


def _part(preset: Path, key: str, value: Any) -> Any:
    """The section `key: value` of `preset`, read from the file it names when `value` is a path to YAML."""
    if not (isinstance(value, str) and value.endswith((".yaml", ".yml"))):
        return value
    part = preset.parent / value
    if not part.is_file():
        raise DataError(f"{preset}: its `{key}` part {value} is missing ({part})")
    return read_mapping(part)


def without_initial_weights(raw: dict[str, Any]) -> dict[str, Any]:
    """The run configuration without the files its network started from (`encoder_weights`, `init_from`):
    the checkpoint's weights replace them, so a run still rebuilds after those files have moved."""
    raw = copy.deepcopy(raw)
    model = (raw.get("model") or {}).get("init_args") or {}
    if "init_from" in model:
        model["init_from"] = None
    network = (model.get("network") or {}).get("init_args") or {}
    if "encoder_weights" in network:
        network["encoder_weights"] = None
    return raw


def instantiate(raw: dict[str, Any], key: str, base: type) -> Any:
    """Build the `key` section (`class_path` / `init_args`, nested) of a run configuration."""
    parser = ArgumentParser(exit_on_error=False)
    parser.add_subclass_arguments(base, key, required=True)
    return getattr(parser.instantiate(parser.parse_object({key: raw[key]})), key)


def load_module(ckpt: str | Path, config: Path | None = None, device: str = "cpu") -> VOModule:
    """The `VOModule` of a checkpoint of `dvo fit` or a weights file, in eval mode on `device`."""
    return load_network(ckpt, config, device).module


def load_run(ckpt: str | Path, config: Path | None = None, device: str = "cpu") -> tuple[VOModule, dict[str, Any]]:
    """`load_network`'s module and run configuration, for the callers that need nothing else."""
    network = load_network(ckpt, config, device)
    return network.module, network.config


@dataclass
class LoadedNetwork:
    """A trained network ready to predict.

    Attributes:
        module: the `VOModule`, in eval mode.
        config: the run configuration it was built from (`run_config`).
        camera: the camera of the frames it trained on (`trained_camera`), None when they had no single one.
    """

    module: VOModule
    config: dict[str, Any]
    camera: Camera | None

    def framing(self, size: tuple[int, int] | None = None,
                to_camera: bool = True) -> tuple[tuple[int, int] | None, Camera | None]:
        """(size, camera) of the `SequenceReader`s that feed it: its camera at `size` (default: its own) when
        it has one and `to_camera`, else frames resized to `size` (default: the training size)."""
        size = size or trained_size(self.config)
        if self.camera is None or not to_camera:
            return size, None
        return None, self.camera.at(size or self.camera.size)

    def reader(self, sequence: Sequence) -> SequenceReader:
        """The sequence's frames as the network trained on them (`framing`)."""
        size, camera = self.framing()
        return SequenceReader(sequence, size, camera=camera)


def load_network(ckpt: str | Path, config: Path | None = None, device: str = "cpu") -> LoadedNetwork:
    """The network of a checkpoint of `dvo fit` or of a weights file (`dvo.weights`), on `device`.

    A checkpoint's module is built from its run configuration (`config`, else `config.yaml` beside
    `checkpoints/`); a weights file holds its configuration and camera, so it needs no run folder (and takes
    no `config`). The weights are read with `weights_only=True`, so a file from elsewhere never runs code on
    loading (`VOModule.load_from_checkpoint` would unpickle the whole file).
    An `eval_seq_len` left to the datamodule becomes the run's training window length, as in `dvo fit`.

    Raises:
        DataError: the file or the run configuration is missing, or the weights do not fit its network.
        ConfigError: a `config` for a weights file.
        CheckpointError: the file is not a readable weights-only checkpoint.
    """
    ckpt = Path(ckpt)
    if not ckpt.is_file():
        raise DataError(f"{ckpt}: checkpoint not found")
    state = load_foreign_checkpoint(ckpt)
    if "state_dict" not in state:
        raise DataError(f"{ckpt}: not a Lightning checkpoint (no state_dict)")
    if is_weights_file(state, ckpt):
        if config is not None:
            raise ConfigError(f"{ckpt}: a weights file holds its run configuration; --config is for checkpoints of "
                              "`dvo fit`")
        raw, where = state["config"], ckpt
        camera = None if state["camera"] is None else Camera.from_dict(state["camera"])
    else:
        raw = run_config(ckpt, config)
        camera, where = trained_camera(raw), config or ckpt.parent.parent / CONFIG_NAME
    module = instantiate(without_initial_weights(raw), "model", L.LightningModule)
    if module.hparams.get("eval_seq_len") is None:
        module.hparams.eval_seq_len = (raw.get("data") or {}).get("init_args", {}).get("seq_len")
    try:
        module.load_state_dict(state["state_dict"])
    except RuntimeError as err:  # missing, unexpected or mis-shaped tensors: torch lists them
        raise DataError(f"{ckpt}: the weights do not fit the network of {where} (width, mode, batch_norm, "
                        f"head_norm?): {' '.join(str(err).split())[:600]}") from None
    return LoadedNetwork(module.to(device).eval(), raw, camera)


def trained_size(raw: dict[str, Any]) -> tuple[int, int] | None:
    """(H, W) of the frames the run trained on, from its data section, or None."""
    size = (raw.get("data") or {}).get("init_args", {}).get("image_size")
    return tuple(size) if size else None


SYNTHETIC_DATA = "dvo.data.datamodules.SyntheticDataModule"  # the class_path of rendered training data


def trained_camera(raw: dict[str, Any]) -> Camera | None:
    """The camera of the frames a run trained on: for rendered data (`SYNTHETIC_DATA`) the renderer's
    (`dvo.render.default_intrinsics` at the training size with the motion's focal ratio); None for real
    footage, whose cameras differ from sequence to sequence (its frames were resized, their intrinsics scaled).
    Settings the data section leaves out take the datamodule's defaults."""
    data = raw.get("data") or {}
    if data.get("class_path") != SYNTHETIC_DATA:
        return None
    from dvo import render  # the renderer, only for rendered data
    from dvo.data.modules.synthetic import SyntheticDataModule

    defaults = {name: p.default for name, p in inspect.signature(SyntheticDataModule).parameters.items()}
    settings = {**defaults, **(data.get("init_args") or {})}
    H, W = settings.get("image_size") or SyntheticDataModule.default_image_size  # the base's option
    focal_ratio = render.MOTIONS[settings["motion"]][2]
    return Camera(render.default_intrinsics((H, W), focal_ratio), (H, W))


def rss_mb() -> float:
    """Resident memory of this process in MiB (Linux: now, from /proc; elsewhere: the peak)."""
    statm = Path("/proc/self/statm")
    if statm.is_file():
        return int(statm.read_text().split()[1]) * resource.getpagesize() / 2**20
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10


class FramesPerSecond(ProgressColumn):
    """The task's speed in frames per second."""

    def render(self, task: Task) -> Text:
        return Text("" if task.speed is None else f"{task.speed:.1f} frames/s", style="progress.data.speed")


def progress_bar() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), FramesPerSecond(),
                    TimeElapsedColumn(), TextColumn("{task.fields[rss]}"), transient=False)


@dataclass
class Prediction:
    """The trajectory of one sequence and how it was computed.

    Attributes:
        trajectory: N poses (frame 0 the origin) with the frames' timestamps.
        seconds: wall time of the prediction (reading frames included).
        rss_mb: frames done -> resident memory (MiB) sampled every `RSS_EVERY` frames.
        attention: the per-frame attention when recorded, else None.
    """

    trajectory: Trajectory
    seconds: float
    rss_mb: dict[int, float] = field(default_factory=dict)
    attention: AttentionRecorder | None = None

    def summary(self, name: str) -> dict[str, Any]:
        frames = len(self.trajectory)
        return {"sequence": name, "frames": frames, "seconds": self.seconds, "fps": frames / self.seconds,
                "rss_mb": {str(k): v for k, v in self.rss_mb.items()}}


def predict_reader(module: VOModule | ExportedProgram, reader: FrameSource, seq_len: int | None = None,
                   chunk: int = CHUNK, attention: bool = False, progress: Progress | None = None) -> Prediction:
    """Stream a whole sequence through the network, `chunk` frames at a time.

    Args:
        module: the trained module (its network and `eval_seq_len`), or an exported program
            (`dvo.export.predict.LoadedProgram.module`: its window, its memory thresholds).
        reader: the sequence at the size to predict at.
        seq_len: window length T (default `module.hparams.eval_seq_len`).
        chunk: frames decoded at a time.
        attention: also record the attention of every frame.
        progress: a rich progress display to report to.
    """
    n = len(reader)
    recorder = AttentionRecorder(n) if attention else None
    stream: StreamingVO | ProgramStream
    if isinstance(module, ExportedProgram):
        stream, device = ProgramStream(module, seq_len, attention), torch.device("cpu")
    else:
        stream = StreamingVO(module.network, window=seq_len or module.eval_seq_len, on_window=recorder,
                             thresholds=module.thresholds(reader.dataset))
        device = next(module.network.parameters()).device
    task = progress.add_task(reader.name, total=n, rss="") if progress is not None else None
    poses, samples = [], {}
    start = time.perf_counter()
    for a in range(0, n, chunk):
        frames = reader.frames(range(a, min(a + chunk, n))).to(device).float() / PIXEL_MAX
        poses += [p for p in map(stream.push, frames) if p is not None]
        done = a + len(frames)
        if done // RSS_EVERY > a // RSS_EVERY:
            samples[done] = rss_mb()
        if progress is not None and task is not None:
            progress.update(task, completed=done, rss=f"{rss_mb():.0f} MiB")
    tail = stream.flush()
    poses += [] if tail is None else [tail]
    T_w = torch.cat(poses).double()
    if len(T_w) != n:
        raise DataError(f"sequence {reader.name}: {len(T_w)} poses for {n} frames")
    return Prediction(Trajectory(T_w, reader.timestamps.double()), time.perf_counter() - start, samples, recorder)


def write_prediction(out: Path, name: str, prediction: Prediction, fmt: str, stem: str | None = None) -> Path:
    """`out/<stem>.txt`, `out/<stem>.json` (the summary of sequence `name`) and, with attention,
    `out/<stem>_attention.npz`, `stem` defaulting to `name`; returns the .txt."""
    stem = stem or name
    path = write_trajectory(inside(out, out / f"{stem}.txt"), prediction.trajectory, fmt)
    write_json(out / f"{stem}.json", prediction.summary(name))
    if prediction.attention is not None:
        prediction.attention.record.save(out / f"{stem}_attention.npz")
    return path


FOOTAGE_STEM = "trajectory"  # the files of a footage prediction: trajectory.txt, .json, .png


def write_footage_prediction(out: Path, name: str, prediction: Prediction, fmt: str = FOOTAGE_FORMAT) -> Path:
    """`write_prediction`'s files of footage `name` as `out/trajectory.*`, and its top view `out/trajectory.png`
    (no ground truth: the estimate alone, on `FOOTAGE_PLANE`); returns the .txt."""
    from dvo.plots import save, top_view  # matplotlib, only for footage

    path = write_prediction(out, name, prediction, fmt, FOOTAGE_STEM)
    figure = top_view(None, {"Estimate": prediction.trajectory.poses[:, :3, 3]}, FOOTAGE_PLANE, title=name)
    save(figure, out / f"{FOOTAGE_STEM}.png")
    return path
