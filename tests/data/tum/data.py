"""Write a tiny TUM RGB-D sequence: `rgb.txt`, `rgb/<stamp>.png`, `groundtruth.txt` (x y z w quaternions)."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

START = 1305031229.5
FRAME_DT = 1 / 30
GT_DT = 0.01


def write_tum(root: Path, name: str = "rgbd_dataset_freiburg1_fake", frames: int = 8, size: tuple[int, int] = (12, 16),
              gt_gap: tuple[float, float] | None = None, seed: int = 0) -> Path:
    """Write one sequence folder under `root`; ground truth at 100 Hz, none inside `gt_gap` (t0, t1) seconds
    after the first frame. Returns the folder."""
    rng = np.random.default_rng(seed)
    folder = root / name
    (folder / "rgb").mkdir(parents=True, exist_ok=True)
    lines = ["# color images", "# file: 'fake.bag'", "# timestamp filename"]
    for i in range(frames):
        stamp = f"{START + i * FRAME_DT:.6f}"
        cv2.imwrite(str(folder / "rgb" / f"{stamp}.png"), rng.integers(0, 256, (*size, 3), dtype=np.uint8))
        lines.append(f"{stamp} rgb/{stamp}.png")
    (folder / "rgb.txt").write_text("\n".join(lines) + "\n")
    gt = ["# ground truth trajectory", "# timestamp tx ty tz qx qy qz qw"]
    for t in np.arange(-0.5, frames * FRAME_DT + 0.5, GT_DT):
        if gt_gap is not None and gt_gap[0] <= t <= gt_gap[1]:
            continue
        half = 0.1 * t / 2
        gt.append(f"{START + t:.4f} {0.2 * t:.4f} 0 {0.1 * t:.4f} 0 {np.sin(half):.6f} 0 {np.cos(half):.6f}")
    (folder / "groundtruth.txt").write_text("\n".join(gt) + "\n")
    return folder


if __name__ == "__main__":
    write_tum(Path(sys.argv[1]))
