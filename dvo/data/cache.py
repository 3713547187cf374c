"""Memory-mapped cache of resized uint8 frames, one `.npy` (N, H, W, 3) file per sequence and size.

The manifest `<stem>.json` beside the data holds the key: the source frame files with their sizes and
modification times, and the target size. A cache is used only when its manifest's key equals the
current one, so changing a frame or the size rebuilds it. Writes are atomic (`dvo.atomic`): the data goes to a
temporary file renamed over it (the data file name carries the key's hash), and the manifest is written the
same way last, so an interrupted prepare never leaves a cache that looks valid.

The manifest also records the data file's size and SHA-256. The size is checked every time a cache is
looked up (one `stat`), so a truncated or overwritten data file is rebuilt instead of failing on read, and so
is a data file whose content is plainly not frames: a few frames of it (`SAMPLED_FRAMES`, evenly spread) each of
one value (all black: zeroed) where the same source frames are not (`_not_frames`; the source is decoded only
then). The checksum, which reads the whole file (seconds for a KITTI sequence at full size), only by `dvo data
prepare` (`problem(..., checksum=True)`), which rebuilds a scrambled cache and says why. Training does
not pay for it: opening a cache stays one `stat`, a memory map and the sampled frames
(`benchmarks/bench_data.py`).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from dvo.atomic import replacing, write_errors, write_text
from dvo.data.sequence import Sequence, SequenceReader, decode_frame

DEFAULT_CACHE_DIR = "data/cache"  # the frame cache of the DataModules and `dvo data prepare`
MANIFEST_VERSION = 2
_HASH_CHARS = 16
_CHUNK = 1 << 20
SAMPLED_FRAMES = 4  # frames of a cache checked for content at every look-up (`_not_frames`)


def cache_key(sequence: Sequence, size: tuple[int, int]) -> dict:
    """The manifest key: source file list with byte sizes and mtimes, and the target (H, W)."""
    files = []
    for frame in sequence.frames:
        stat = frame.stat()
        files.append([str(frame.resolve()), stat.st_size, stat.st_mtime_ns])
    return {"version": MANIFEST_VERSION, "size": list(size), "files": files}


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:_HASH_CHARS]


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes, in hex (as `sha256sum` prints it)."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def _not_frames(sequence: Sequence, size: tuple[int, int], data: Path) -> str | None:
    """Why the data file `data` plainly does not hold the sequence's frames, judged on `SAMPLED_FRAMES` of them
    evenly spread: each is one value (all black: zeroed, or never written) where the same frames decoded from the
    source are not. None when they are not constant, when the source's are constant too, or when numpy cannot
    read the file as the cache it should be (`SequenceReader` names that)."""
    try:
        frames = np.load(data, mmap_mode="r")
    except (OSError, ValueError):
        return None
    if frames.shape != (len(sequence), *size, 3) or not len(sequence):
        return None
    indices = sorted({round(i * (len(sequence) - 1) / (SAMPLED_FRAMES - 1)) for i in range(SAMPLED_FRAMES)})
    if any(frames[i].min() != frames[i].max() for i in indices):
        return None
    if all(np.ptp(decode_frame(sequence, i, size)) == 0 for i in indices):
        return None
    values = sorted({int(frames[i].flat[0]) for i in indices})
    return (f"{data} holds frames of one value (frames {', '.join(map(str, indices))}: every pixel "
            f"{' or '.join(map(str, values))}) where its source frames vary (zeroed or overwritten)")


class FrameCache:
    """Frame caches under `directory`, keyed by source and size."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    def _stem(self, sequence: Sequence, size: tuple[int, int]) -> str:
        """Names one cache per frame list and size: a rebuild replaces the stale data of the same frames only,
        so runs reading other frames of a sequence (another `frame_step`) never delete each other's."""
        source = _digest("\n".join(str(frame.resolve()) for frame in sequence.frames))
        return f"{sequence.dataset}-{sequence.name}-{size[0]}x{size[1]}-{source}"

    def manifest_path(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        return self.directory / f"{self._stem(sequence, size)}.json"

    def _check(self, sequence: Sequence, size: tuple[int, int], checksum: bool) -> tuple[Path, str | None]:
        """The data file the current key names, and why the cache cannot be used (None when it can)."""
        key = cache_key(sequence, size)
        data = self.directory / f"{self._stem(sequence, size)}-{_digest(json.dumps(key))}.npy"
        try:
            stored = json.loads(self.manifest_path(sequence, size).read_text())
        except (OSError, ValueError):
            return data, "no cache yet"
        if not isinstance(stored, dict) or stored.get("key") != key or stored.get("data") != data.name:
            return data, "the frames or the size changed"
        if not data.is_file():
            return data, f"{data} is missing"
        if (found := data.stat().st_size) != stored.get("bytes"):
            return data, f"{data} is {found} bytes, its manifest says {stored.get('bytes')} (truncated or overwritten)"
        if checksum and file_sha256(data) != stored.get("sha256"):
            return data, f"{data} differs from its manifest's SHA-256 (damaged)"
        return data, _not_frames(sequence, size, data)

    def problem(self, sequence: Sequence, size: tuple[int, int], checksum: bool = False) -> str | None:
        """Why the cache cannot be used as it is (missing, stale, a data file of another size or of frames of one
        value, or with `checksum` one whose content changed), or None when it can."""
        return self._check(sequence, size, checksum)[1]

    def lookup(self, sequence: Sequence, size: tuple[int, int]) -> Path | None:
        """The data file of a valid cache (key, data size and sampled frames checked), or None when missing,
        stale, truncated or not frames."""
        data, problem = self._check(sequence, size, checksum=False)
        return None if problem else data

    def build(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        """Decode, resize and write every frame (`dvo.atomic.replacing`, the file's room claimed before the memory
        map is written, so that a full disk is a one-line `WriteError`, not a SIGBUS); returns the data file."""
        stem = self._stem(sequence, size)
        manifest = self.directory / f"{stem}.json"
        with write_errors(manifest):
            manifest.unlink(missing_ok=True)
        key = json.dumps(cache_key(sequence, size))
        data = self.directory / f"{stem}-{_digest(key)}.npy"
        with replacing(data) as partial:
            frames = np.lib.format.open_memmap(partial, mode="w+", dtype=np.uint8, shape=(len(sequence), *size, 3))
            with partial.open("r+b") as f:
                os.posix_fallocate(f.fileno(), 0, os.fstat(f.fileno()).st_size)
            for index in range(len(sequence)):
                frames[index] = decode_frame(sequence, index, size)
            frames.flush()
            del frames
            record = {"data": data.name, "key": json.loads(key), "bytes": partial.stat().st_size,
                      "sha256": file_sha256(partial)}
        for old in self.directory.glob(f"{stem}-*.npy"):
            if old != data:
                old.unlink()
        write_text(manifest, json.dumps(record))
        return data

    def get(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        """The data file, built first when missing, stale, truncated or not frames."""
        return self.lookup(sequence, size) or self.build(sequence, size)

    def reader(self, sequence: Sequence, size: tuple[int, int]) -> SequenceReader:
        """A `SequenceReader` of the sequence served from this cache (built on first use)."""
        return SequenceReader(sequence, size, self.get(sequence, size))
