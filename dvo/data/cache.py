"""Memory-mapped cache of resized uint8 frames, one `.npy` (N, H, W, 3) file per sequence and size.

The manifest `<stem>.json` beside the data holds the key: the source frame files with their sizes and
modification times, and the target size. A cache is used only when its manifest's key equals the
current one, so changing a frame or the size rebuilds it. Writes are atomic: the data goes to a
temporary file that `os.replace` renames (the data file name carries the key's hash), and the manifest
is written the same way last, so an interrupted prepare never leaves a cache that looks valid.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from dvo.data.sequence import Sequence, SequenceReader, decode_frame

MANIFEST_VERSION = 1
_HASH_CHARS = 16


def cache_key(sequence: Sequence, size: tuple[int, int]) -> dict:
    """The manifest key: source file list with byte sizes and mtimes, and the target (H, W)."""
    files = []
    for frame in sequence.frames:
        stat = frame.stat()
        files.append([str(frame.resolve()), stat.st_size, stat.st_mtime_ns])
    return {"version": MANIFEST_VERSION, "size": list(size), "files": files}


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:_HASH_CHARS]


class FrameCache:
    """Frame caches under `directory`, keyed by source and size."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    def _stem(self, sequence: Sequence, size: tuple[int, int]) -> str:
        source = _digest(str(sequence.frames[0].parent.resolve()))
        return f"{sequence.dataset}-{sequence.name}-{size[0]}x{size[1]}-{source}"

    def manifest_path(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        return self.directory / f"{self._stem(sequence, size)}.json"

    def lookup(self, sequence: Sequence, size: tuple[int, int]) -> Path | None:
        """The data file of a valid cache, or None when missing or stale."""
        manifest = self.manifest_path(sequence, size)
        try:
            stored = json.loads(manifest.read_text())
        except (OSError, ValueError):
            return None
        key = json.dumps(cache_key(sequence, size))
        data = self.directory / stored.get("data", "")
        if stored.get("key_hash") != _digest(key) or stored.get("key") != json.loads(key) or not data.is_file():
            return None
        return data

    def build(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        """Decode, resize and write every frame; returns the data file."""
        self.directory.mkdir(parents=True, exist_ok=True)
        stem = self._stem(sequence, size)
        manifest = self.directory / f"{stem}.json"
        manifest.unlink(missing_ok=True)
        key = json.dumps(cache_key(sequence, size))
        data = self.directory / f"{stem}-{_digest(key)}.npy"
        partial = data.with_name(f"{data.name}.tmp-{os.getpid()}")
        frames = np.lib.format.open_memmap(partial, mode="w+", dtype=np.uint8, shape=(len(sequence), *size, 3))
        try:
            for index in range(len(sequence)):
                frames[index] = decode_frame(sequence, index, size)
            frames.flush()
            del frames
            os.replace(partial, data)
        finally:
            partial.unlink(missing_ok=True)
        for old in self.directory.glob(f"{stem}-*.npy"):
            if old != data:
                old.unlink()
        record = {"key_hash": _digest(key), "data": data.name, "key": json.loads(key)}
        partial_manifest = manifest.with_name(f"{manifest.name}.tmp-{os.getpid()}")
        partial_manifest.write_text(json.dumps(record))
        os.replace(partial_manifest, manifest)
        return data

    def get(self, sequence: Sequence, size: tuple[int, int]) -> Path:
        """The data file, built first when missing or stale."""
        return self.lookup(sequence, size) or self.build(sequence, size)

    def reader(self, sequence: Sequence, size: tuple[int, int]) -> SequenceReader:
        """A `SequenceReader` of the sequence served from this cache (built on first use)."""
        return SequenceReader(sequence, size, self.get(sequence, size))
