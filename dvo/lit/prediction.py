"""Trajectory files from `dvo predict`: one KITTI or TUM file per predicted sequence.

    dvo predict --config conf/demo.yaml --ckpt_path runs/x/checkpoints/last.ckpt \\
        --trainer.callbacks+=dvo.lit.prediction.TrajectoryWriter \\
        --trainer.callbacks.out_dir DIR --trainer.callbacks.format kitti

KITTI files hold one 3x4 pose per frame (line i = frame i), TUM files the frames' own timestamps, both
readable unchanged by the KITTI devkit, the TUM tools and evo. Frame 0 is the origin.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import BasePredictionWriter

from dvo.trajectory import Trajectory, check_format, file_format, write_trajectory

PREDICTIONS_DIR = "predictions"  # inside the run directory


class TrajectoryWriter(BasePredictionWriter):
    """Writes `<out_dir>/<sequence>.txt` for each sequence `VOModule.predict_step` returns.

    Args:
        out_dir: folder of the files; None: `predictions/` in the run directory (`trainer.default_root_dir`).
        format: "kitti" | "tum" | "auto" (the sequence's own dataset format).
    """

    def __init__(self, out_dir: str | None = None, format: str = "auto") -> None:
        super().__init__(write_interval="batch")
        check_format(format)
        self.out_dir, self.format = out_dir, format
        self.written: list[Path] = []

    def folder(self, trainer: L.Trainer) -> Path:
        return Path(self.out_dir) if self.out_dir is not None else Path(trainer.default_root_dir) / PREDICTIONS_DIR

    def write_on_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, prediction: dict[str, Any],
                           batch_indices: Any, batch: Any, batch_idx: int, dataloader_idx: int = 0) -> None:
        """prediction: `sequence`, `dataset` (lists of B), `timestamps` (B, N), `poses` (B, N, 4, 4)."""
        for name, dataset, stamps, poses in zip(prediction["sequence"], prediction["dataset"],
                                                prediction["timestamps"], prediction["poses"], strict=True):
            trajectory = Trajectory(poses.detach().cpu().double(), stamps.detach().cpu().double())
            fmt = file_format(self.format, dataset)
            self.written.append(write_trajectory(self.folder(trainer) / f"{name}.txt", trajectory, fmt))

