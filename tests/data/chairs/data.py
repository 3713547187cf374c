"""Write a tiny FlyingChairs release: `data/NNNNN_img1.ppm`, `_img2.ppm`, `_flow.flo`, `FlyingChairs_train_val.txt`."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from dvo.data.chairs import write_flo


def write_chairs(root: Path, split: tuple[int, ...] = (1, 1, 2), size: tuple[int, int] = (8, 12),
                 seed: int = 0) -> Path:
    """One pair per entry of `split` (1 train, 2 val); returns the `FlyingChairs_release` folder."""
    rng = np.random.default_rng(seed)
    release = root / "FlyingChairs_release"
    (release / "data").mkdir(parents=True, exist_ok=True)
    for i in range(1, len(split) + 1):
        for part in ("img1", "img2"):
            cv2.imwrite(str(release / "data" / f"{i:05d}_{part}.ppm"), rng.integers(0, 256, (*size, 3), dtype=np.uint8))
        write_flo(release / "data" / f"{i:05d}_flow.flo", rng.normal(size=(*size, 2)).astype(np.float32))
    (release / "FlyingChairs_train_val.txt").write_text("".join(f"{code}\n" for code in split))
    return release


if __name__ == "__main__":
    write_chairs(Path(sys.argv[1]))
