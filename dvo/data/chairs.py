"""FlyingChairs: `data/NNNNN_img1.ppm`, `_img2.ppm`, `_flow.flo`, split file `FlyingChairs_train_val.txt`.

Line i of the split file (1 = train, 2 = val) belongs to pair i + 1; a list whose length differs from
the number of pairs on disk is an error that says both counts. `.flo` is the Middlebury format: float32
202021.25 ("PIEH"), int32 width, int32 height, then H x W interleaved (u, v) float32. The writers
(`write_flo`, `write_pair`, `write_split`) produce this layout, e.g. for `dvo synth --flow`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from dvo.data.images import read_rgb, write_rgb
from dvo.errors import DataError, FormatError

FLO_MAGIC = 202021.25
FLO_HEADER_BYTES = 12
SPLIT_FILE = "FlyingChairs_train_val.txt"
SPLIT_CODES = {"train": 1, "val": 2}
DATA_DIR = "data"
IMAGE_SUFFIXES = ("_img1.ppm", "_img2.ppm")
FLOW_SUFFIX = "_flow.flo"
PAIR_DIGITS = 5  # pair names 00001 ... 99999, in the order of the split file's lines
_MAX_FLO_SIDE = 1 << 16  # larger sides are a corrupt header, not an image


def read_flo(path: str | Path) -> np.ndarray:
    """Middlebury `.flo` -> (H, W, 2) float32 flow (u, v) in pixels."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: flow file is missing")
    raw = path.read_bytes()
    if len(raw) < FLO_HEADER_BYTES:
        raise FormatError(path, f"{len(raw)} bytes, shorter than the {FLO_HEADER_BYTES}-byte .flo header")
    magic = np.frombuffer(raw, "<f4", 1)[0]
    if magic != np.float32(FLO_MAGIC):
        raise FormatError(path, f"not a Middlebury .flo file (magic {magic}, expected {FLO_MAGIC})")
    width, height = (int(v) for v in np.frombuffer(raw, "<i4", 2, offset=4))
    if not (0 < width < _MAX_FLO_SIDE and 0 < height < _MAX_FLO_SIDE):
        raise FormatError(path, f"bad size {width}x{height} in the header")
    expected = FLO_HEADER_BYTES + 8 * width * height
    if len(raw) != expected:
        raise FormatError(path, f"{len(raw)} bytes, expected {expected} for {width}x{height} flow")
    return np.frombuffer(raw, "<f4", 2 * width * height, offset=FLO_HEADER_BYTES).reshape(height, width, 2).copy()


def write_flo(path: str | Path, flow: np.ndarray) -> None:
    """Write (H, W, 2) flow as a Middlebury `.flo` file."""
    flow = np.asarray(flow, dtype="<f4")
    if flow.ndim != 3 or flow.shape[2] != 2:
        raise ValueError(f"flow must have shape (H, W, 2), got {flow.shape}")
    header = np.array([FLO_MAGIC], "<f4").tobytes() + np.array(flow.shape[1::-1], "<i4").tobytes()
    Path(path).write_bytes(header + flow.tobytes())


def pair_paths(root: str | Path, number: int) -> tuple[Path, Path, Path]:
    """(img1, img2, flow) paths of pair `number` (1-based, the split file's line) under `root`."""
    if not 0 < number < 10**PAIR_DIGITS:
        raise ValueError(f"pair numbers run from 1 to {10**PAIR_DIGITS - 1}, got {number}")
    data, stem = Path(root) / DATA_DIR, f"{number:0{PAIR_DIGITS}d}"
    return data / f"{stem}{IMAGE_SUFFIXES[0]}", data / f"{stem}{IMAGE_SUFFIXES[1]}", data / f"{stem}{FLOW_SUFFIX}"


def write_pair(root: str | Path, number: int, image_1: np.ndarray, image_2: np.ndarray, flow: np.ndarray) -> None:
    """Write pair `number`: RGB uint8 (H, W, 3) images and their (H, W, 2) flow, creating `root/data`."""
    first, second, flow_file = pair_paths(root, number)
    write_rgb(first, image_1)
    write_rgb(second, image_2)
    write_flo(flow_file, flow)


def write_split(root: str | Path, codes: Sequence[int]) -> None:
    """Write the split file of `root`: one code (1 train, 2 val) per pair, in pair order."""
    Path(root, SPLIT_FILE).write_text("".join(f"{code}\n" for code in codes))


def read_split(path: Path) -> np.ndarray:
    """(N,) int codes of the split file (1 train, 2 val)."""
    if not path.is_file():
        raise DataError(f"{path}: split file is missing")
    codes = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if line.strip() not in ("1", "2"):
            raise FormatError(path, f"expected 1 (train) or 2 (val), got {line.strip()!r}", number)
        codes.append(int(line))
    return np.array(codes)


def list_pairs(root: str | Path, split: str) -> list[tuple[Path, Path, Path]]:
    """(img1, img2, flow) paths of `split` ("train", "val" or "all") under the `FlyingChairs_release` root."""
    root = Path(root)
    data = root / DATA_DIR
    firsts = sorted(data.glob(f"*{IMAGE_SUFFIXES[0]}"))
    if not firsts:
        raise DataError(f"{data}: no FlyingChairs pairs (*_img1.ppm)")
    pairs = []
    for first in firsts:
        stem = first.name.removesuffix(IMAGE_SUFFIXES[0])
        pair = (first, data / f"{stem}{IMAGE_SUFFIXES[1]}", data / f"{stem}{FLOW_SUFFIX}")
        for part in pair[1:]:
            if not part.is_file():
                raise DataError(f"{part}: missing (pair {stem})")
        pairs.append(pair)
    codes = read_split(root / SPLIT_FILE)
    if len(codes) != len(pairs):
        raise DataError(f"{root / SPLIT_FILE}: {len(codes)} lines for the {len(pairs)} pairs in {data}")
    if split == "all":
        return pairs
    if split not in SPLIT_CODES:
        raise DataError(f"unknown FlyingChairs split {split!r}, expected train, val or all")
    chosen = [p for p, code in zip(pairs, codes, strict=True) if code == SPLIT_CODES[split]]
    if not chosen:
        raise DataError(f"{root / SPLIT_FILE}: the {split} split is empty")
    return chosen


class ChairsDataset(torch.utils.data.Dataset):
    """Image pairs with their flow.

    Each item: `images` uint8 (2, 3, H, W), `flow` float32 (2, H, W) (u, v), `name` str, `dataset` "chairs".
    """

    def __init__(self, root: str | Path, split: str = "train") -> None:
        self.pairs = list_pairs(root, split)

    def __len__(self) -> int:
        return len(self.pairs)

    def __getitem__(self, index: int) -> dict:
        first, second, flow_file = self.pairs[index]
        image_1, image_2 = read_rgb(first), read_rgb(second)
        flow = read_flo(flow_file)
        if image_1.shape != image_2.shape or flow.shape[:2] != image_1.shape[:2]:
            raise DataError(f"{first}: pair sizes differ (img1 {image_1.shape[:2]}, img2 {image_2.shape[:2]}, "
                            f"flow {flow.shape[:2]})")
        images = torch.from_numpy(np.stack([image_1, image_2])).permute(0, 3, 1, 2).contiguous()
        return {"images": images, "flow": torch.from_numpy(flow).permute(2, 0, 1).contiguous(),
                "name": first.name.removesuffix(IMAGE_SUFFIXES[0]), "dataset": "chairs"}
