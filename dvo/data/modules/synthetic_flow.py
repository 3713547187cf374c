"""`SyntheticFlowDataModule`: FlyingChairs-like pairs with exact optical flow, rendered on first use."""

from __future__ import annotations

from pathlib import Path
from typing import cast

from jsonargparse.typing import NonNegativeInt, PositiveInt

from dvo.data.modules.chairs import ChairsDataModule
from dvo.data.modules.synthetic import SYNTH_IMAGE_SIZE, render_once
from dvo.render import generate_flow


class SyntheticFlowDataModule(ChairsDataModule):
    """FlyingChairs-like pairs with exact optical flow, rendered on first use (`dvo synth --flow`): the
    paper's FlyingChairs pretraining of the encoder on data the renderer makes.

    The pairs live in `root/flow-<motion>-<pairs>-<H>x<W>-seed<seed>-gap<gap>` (and `-obj<room_objects>` when
    given), rendered into a temporary folder renamed when complete, and are read by the FlyingChairs reader.

    Args:
        root: parent folder of the rendered sets.
        pairs: number of pairs (the last 10 % validate).
        image_size: [H, W] (multiples of 64 for FlowNetS).
        seed: rendering seed (use another than the VO data's, so that no scene is shared).
        motion: a renderer motion (`dvo.render.MOTIONS`): "car", "road" (KITTI-like streets) or "handheld".
        gap: frames between the two images of a pair.
        batch_size, num_workers: see `ChairsDataModule`.
        room_objects: furniture boxes of each hand-held room (default 14, `dvo.render.scenes.ROOM_OBJECTS`);
            hand-held motion only.
    """

    def __init__(self, root: str = "data/synthetic", pairs: int = 1000, image_size: list[int] | None = None,
                 seed: int = 100, motion: str = "car", gap: int = 1, batch_size: PositiveInt = 16,
                 num_workers: NonNegativeInt = 0, room_objects: int | None = None) -> None:
        size = list(SYNTH_IMAGE_SIZE if image_size is None else image_size)
        objects = "" if room_objects is None else f"-obj{room_objects}"
        folder = Path(root) / f"flow-{motion}-{pairs}-{size[0]}x{size[1]}-seed{seed}-gap{gap}{objects}"
        super().__init__(str(folder), batch_size, num_workers)
        self.pairs, self.seed, self.motion, self.gap = pairs, seed, motion, gap
        self.room_objects = room_objects
        self.size = cast("tuple[int, int]", tuple(size))

    def prepare_data(self) -> None:
        """Render the pairs unless they are complete already."""
        render_once(Path(self.root), lambda out: generate_flow(out, self.pairs, self.size, self.seed, self.motion,
                                                               self.gap, room_objects=self.room_objects))
