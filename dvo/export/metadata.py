"""What an exported program declares about itself: the `dvo.json` record stored inside every export.

Both formats carry the same JSON object: a `.pt2` file as the extra file `dvo.json`
(`torch.export.save(..., extra_files=...)`), an ONNX file as the model's metadata property `dvo`.
Only the standard library is used, so the deployment driver (`dvo.export.runtime`) reads it without torch.
"""

from __future__ import annotations

import json
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path
from typing import Any

from dvo.errors import DataError

FORMAT_VERSION = 1  # of the exported step: its inputs, outputs and this record
METADATA_KEY = "dvo"  # ONNX metadata property
METADATA_FILE = "dvo.json"  # extra file of a .pt2 archive
INPUT_NAME, OUTPUT_NAME = "frames", "poses"  # of the ONNX graph


@dataclass(frozen=True)
class ExportMetadata:
    """The contract of an exported window step (docs/prediction.md, "Exporting").

    Attributes:
        format_version: `FORMAT_VERSION` of the dvo that wrote the file.
        image_size: (H, W) of the frames the program takes.
        window: T, frames per window; the program maps (T, 3, H, W) uint8 to (T, 4, 4) float32.
        stride: frames between window starts (T - 1: consecutive windows share one frame).
        mode: the network's ablation (`full`, `tracking`, `no_temporal`, `no_spatial`).
        thresholds: (theta_rot rad, theta_trans m) of the memory selection baked into the program.
        source: the checkpoint file it was exported from.
        dvo_version: the package version that wrote it.
        precision: the program's arithmetic, `fp32`, `bf16` or `int8` (`dvo.export.precision`).
        calibration: the frames int8's activation ranges were calibrated on (split, data, sequences, windows,
            frames, method), None for the other precisions.
        camera: the camera of the frames it takes, `{"K": 3x3, "size": [H, W]}` (`dvo.data.camera.Camera`, the
            network's at the exported size), None for a network trained on real frames (frames are resized).

    Files written before `precision`, `calibration` and `camera` existed read as fp32 without a camera.
    """

    format_version: int
    image_size: tuple[int, int]
    window: int
    stride: int
    mode: str
    thresholds: tuple[float, float]
    source: str
    dvo_version: str
    precision: str = "fp32"
    calibration: dict[str, Any] | None = None
    camera: dict[str, Any] | None = None

    @property
    def input_shape(self) -> tuple[int, int, int, int]:
        """(T, 3, H, W) of the program's input."""
        return (self.window, 3, *self.image_size)

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str | None, path: str | Path) -> ExportMetadata:
        """Parse and check the record of the file at `path`.

        Raises:
            DataError: no record (not a dvo export), malformed, or of a format version this dvo does not know.
        """
        if not text:
            raise DataError(f"{path}: not a dvo export (no `{METADATA_FILE}` record; write it with `dvo export`)")
        try:
            raw = json.loads(text)
            version = raw["format_version"]
        except (ValueError, TypeError, KeyError):
            raise DataError(f"{path}: the dvo export record is malformed (no format_version)") from None
        if version != FORMAT_VERSION:
            raise DataError(f"{path}: export format version {version!r} is unknown to this dvo (it reads version "
                            f"{FORMAT_VERSION}); export the checkpoint again with this version's `dvo export`")
        names = {f.name for f in fields(cls)}
        required = {f.name for f in fields(cls) if f.default is MISSING}
        if missing := sorted(required - set(raw)):
            raise DataError(f"{path}: the dvo export record lacks {', '.join(missing)}")
        raw["image_size"], raw["thresholds"] = tuple(raw["image_size"]), tuple(raw["thresholds"])
        return cls(**{k: raw[k] for k in names & set(raw)})
