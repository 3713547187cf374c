"""Write a tiny KITTI odometry tree: `ROOT/sequences/NN/{image_k/NNNNNN.png, times.txt, calib.txt}`,
`ROOT/poses/NN.txt` (camera moving forward 1 m per frame while turning slowly)."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

FX, CX, CY = 20.0, 11.5, 7.5


def pose_rows(frames: int) -> np.ndarray:
    """(frames, 12) KITTI pose rows."""
    rows = []
    for i in range(frames):
        angle = 0.02 * i
        R = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
        rows.append(np.hstack([R, [[0.1 * i], [0.0], [1.0 * i]]]).reshape(-1))
    return np.array(rows)


def write_kitti(root: Path, name: str = "00", frames: int = 6, size: tuple[int, int] = (16, 24),
                camera: str = "image_2", labelled: bool = True, poses: bool = True, seed: int = 0) -> Path:
    """Write sequence `name` under `root`; returns the sequence folder."""
    rng = np.random.default_rng(seed)
    folder = root / "sequences" / name
    (folder / camera).mkdir(parents=True, exist_ok=True)
    for i in range(frames):
        cv2.imwrite(str(folder / camera / f"{i:06d}.png"), rng.integers(0, 256, (*size, 3), dtype=np.uint8))
    (folder / "times.txt").write_text("".join(f"{0.1 * i:e}\n" for i in range(frames)))
    P = np.array([[FX, 0, CX, 0], [0, FX, CY, 0], [0, 0, 1, 0]]).reshape(-1)
    rows = [P, P, P, P, np.eye(4)[:3].reshape(-1)]
    labels = ["P0: ", "P1: ", "P2: ", "P3: ", "Tr: "] if labelled else ["", ""]
    text = "".join(f"{label}{' '.join(f'{v:e}' for v in row)}\n" for label, row in zip(labels, rows, strict=False))
    (folder / "calib.txt").write_text(text)
    if poses:
        (root / "poses").mkdir(exist_ok=True)
        np.savetxt(root / "poses" / f"{name}.txt", pose_rows(frames), fmt="%e")
    return folder


if __name__ == "__main__":
    write_kitti(Path(sys.argv[1]))
