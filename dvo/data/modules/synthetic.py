"""`SyntheticDataModule`, the embedded default: sequences rendered on first use (`dvo.render`), on the shared base
(`dvo.data.modules.base.VODataModule`); `render_once`, the one-process-at-a-time rendering into a partial folder
that `SyntheticFlowDataModule` shares."""

from __future__ import annotations

import dataclasses
import fcntl
import os
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from jsonargparse.typing import NonNegativeInt, PositiveInt

from dvo.data.modules.base import VODataModule
from dvo.data.sequence import Sequence
from dvo.datasets import profile, synthetic_layout
from dvo.errors import ConfigError
from dvo.render import generate

SYNTH_IMAGE_SIZE = [64, 192]  # H, W
TEST_PREFIX = "test-"  # names of the separate synthetic test set's sequences
_COMPLETE = ".complete"


def render_once(folder: Path, render: Callable[[Path], object], resume: bool = False) -> Path:
    """`render(partial)` into `<folder>.partial` beside `folder`, renamed to `folder` when complete (marked by a
    `.complete` file); nothing happens when `folder` is complete already. Returns `folder`.

    One process renders at a time (the lock file `.<folder name>.lock` beside it): another one, a second
    sweep cell or a DDP rank, waits and then finds the dataset complete. An interrupted render leaves
    `partial`; with `resume` the next `render(partial)` continues it (the renderer keeps what is finished),
    without it starts over.
    """
    if (folder / _COMPLETE).is_file():
        return folder
    with exclusive(folder.with_name(f".{folder.name}.lock")):
        if not (folder / _COMPLETE).is_file():
            partial = folder.with_name(f"{folder.name}.partial")
            if not resume:
                shutil.rmtree(partial, ignore_errors=True)
            render(partial)
            (partial / _COMPLETE).touch()
            shutil.rmtree(folder, ignore_errors=True)
            os.replace(partial, folder)
    return folder


@contextmanager
def exclusive(lock: Path) -> Iterator[None]:
    """Hold an exclusive lock on the file `lock` (created if missing) for the block; others wait for it."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class SyntheticDataModule(VODataModule):
    """The embedded default: synthetic sequences rendered on first use (no download), read with the
    KITTI or TUM reader of their layout.

    The data lives in `root/<layout>-<motion>-<sequences>x<frames>-<H>x<W>-seed<seed>-tl<fraction>` (and
    `-obj<room_objects>` when given, `-every<render_step>` when above 1), so
    other generation settings never reuse stale frames; it is generated into a partial folder renamed
    when complete, and a render interrupted part way resumes from the sequences it finished
    (`render_once`). The last `val_count` sequences form the val split, the others train; the test split is the
    val split, or, with `test_count` > 0, a separate dataset of `test_count` sequences of `test_frames` frames
    rendered from `test_seed` (other streets, other motion, longer sequences), named `test-<name>`.

    Args:
        root: parent folder of the generated datasets.
        layout: "kitti" or "tum" (also the `dataset` name the samples carry).
        motion: a renderer motion (`dvo.render.MOTIONS`): "car", "road" (KITTI-like streets), "handheld",
            "handheld-varied" (pace and reach drawn per sequence), "handheld-quick" (that, about 3x quicker) or
            "handheld-turns" (handheld-quick's turns, handheld's translation speeds).
        sequences: number of sequences generated.
        frames: frames per sequence.
        seed: generation seed.
        textureless_fraction: share of each sequence rendered without texture.
        val_count: sequences held out for val (and test, when `test_count` is 0).
        test_count: sequences of the separate test set (0: none, test on the val sequences).
        test_frames: frames per test sequence (default `frames`).
        test_seed: generation seed of the test set (default `seed + 1`; must differ from `seed`).
        test_textureless_fraction: that of the test set (default `textureless_fraction`).
        room_objects: furniture boxes of each hand-held room, training and test sets (default 14,
            `dvo.render.scenes.ROOM_OBJECTS`); hand-held motion only.
        render_step: render only every k-th frame of each sequence's `frames` (training and test sets): the
            frames `frame_step: k` reads from the full footage, the same rooms and paths, at 1/k of the
            rendering time; read them with `frame_step: 1` (`train_phases` has no other phases to take).
        Research switches (docs/model.md, "Research switches"): `test_count`, `test_frames`, `test_seed`,
            `test_textureless_fraction`, `render_step`.
        **kwargs: `VODataModule`'s windows and cache (not the splits: the sequences give them); `image_size`
            [H, W] rendered (and served), default [64, 192].
    """

    default_image_size = SYNTH_IMAGE_SIZE

    def __init__(self, root: str = "data/synthetic", layout: str = "kitti", motion: str = "car", sequences: int = 4,
                 frames: int = 300, seed: int = 0, textureless_fraction: float = 0.0, val_count: int = 1,
                 test_count: NonNegativeInt = 0, test_frames: int | None = None, test_seed: int | None = None,
                 test_textureless_fraction: float | None = None, room_objects: int | None = None,
                 render_step: PositiveInt = 1, **kwargs: Any) -> None:
        test_seed = seed + 1 if test_seed is None else test_seed
        if test_count and test_seed == seed:
            raise ConfigError(f"test_seed must differ from seed ({seed}): the test set would repeat the training "
                              "streets")
        names = synthetic_names(layout, sequences)
        held = names[len(names) - val_count :] if val_count else []
        test = [f"{TEST_PREFIX}{name}" for name in synthetic_names(layout, test_count)] if test_count else held
        super().__init__(train_sequences=names[: len(names) - val_count], val_sequences=held, test_sequences=test,
                         **kwargs)
        if self.image_size is None:
            raise ConfigError("SyntheticDataModule renders at an image_size [H, W]; [] (native size) has none")
        size = self.image_size
        self.layout, self.motion, self.room_objects, self.render_step = layout, motion, room_objects, render_step
        # name prefix -> (sequences, frames, seed, textureless fraction)
        self.datasets = {"": (sequences, frames, seed, textureless_fraction)}
        if test_count:
            test_tl = textureless_fraction if test_textureless_fraction is None else test_textureless_fraction
            self.datasets[TEST_PREFIX] = (test_count, test_frames or frames, test_seed, test_tl)
        objects = "" if room_objects is None else f"-obj{room_objects}"
        every = "" if render_step == 1 else f"-every{render_step}"
        self.folders = {prefix: Path(root) / (f"{layout}-{motion}-{count}x{n}-{size[0]}x{size[1]}-seed{s}-tl{tl:g}"
                                              f"{objects}{every}")
                        for prefix, (count, n, s, tl) in self.datasets.items()}
        self.folder = self.folders[""]

    def generate(self) -> Path:
        """Render the datasets (training and, with `test_count`, test) unless complete; returns the training one."""
        for prefix in self.datasets:
            self._render(prefix)
        return self.folder

    def _render(self, prefix: str) -> Path:
        count, frames, seed, textureless = self.datasets[prefix]
        size = self.image_size
        assert size is not None  # checked in __init__: a synthetic dataset has a size (its folder names it)
        # the partial folder is render_once's own: the renderer resumes it
        return render_once(self.folders[prefix], lambda out: generate(
            out, self.layout, count, frames, size, seed, self.motion, textureless, room_objects=self.room_objects,
            force=True, resume=True, render_step=self.render_step), resume=True)

    def read_sequence(self, name: str) -> Sequence:
        prefix = TEST_PREFIX if name.startswith(TEST_PREFIX) else ""
        self._render(prefix)  # only the dataset read: testing on another test set renders no training data
        folder, stored = self.folders[prefix], name[len(prefix):]
        sequence = profile(self.layout).read_sequence(folder, stored, "image_2", "error")
        return dataclasses.replace(sequence, name=name)



def synthetic_names(layout: str, count: int) -> list[str]:
    """The names `dvo.render.generate` gives `count` sequences of `layout`."""
    prefix = synthetic_layout(layout).prefix
    return [f"{prefix}{i:02d}" for i in range(count)]
