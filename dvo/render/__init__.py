"""The synthetic renderer: textured box scenes, exact ray casting, car-like and hand-held motion, the
KITTI and TUM layouts and FlyingChairs-like flow pairs (`dvo synth`, `SyntheticDataModule`).

One module per job, each importing only those before it:

- `textures`: the lattice hash, value noise, the texture of a surface and the sky;
- `scenes`: `Scene` (oriented boxes), the street and the furnished room around a camera path;
- `camera`: intrinsics, pixel rays, per-box culling, ray casting and shading (`render`, `Render`);
- `motions`: the car-like and hand-held camera paths;
- `sequence`: `SyntheticSequence` and `make_sequence`, everything of one sequence from its seed;
- `writers`: a sequence in the KITTI or TUM layout;
- `jobs`: `generate`, whole datasets rendered in resumable jobs in worker processes;
- `flow`: exact optical flow, its validity mask and `generate_flow`'s flow pairs.

Everything is deterministic given the seed. The names below are re-exported for convenience; nothing
here imports `dvo.data.datamodules` or `dvo.lit`, and `dvo.datasets` imports the writers when first used.
"""

from dvo.render.camera import Render, default_intrinsics, pixel_rays, render, to_uint8
from dvo.render.flow import FlowSetSummary, flow_mask, flow_pair, flow_sequence, generate_flow, optical_flow
from dvo.render.jobs import LAYOUTS, check_out, generate
from dvo.render.motions import car_motion, handheld_motion
from dvo.render.scenes import ROOM_OBJECTS, Scene, room_scene, street_scene
from dvo.render.sequence import MOTIONS, SEED_STRIDE, SyntheticSequence, make_sequence
from dvo.render.writers import write_kitti_sequence, write_tum_sequence

__all__ = [
    "LAYOUTS",
    "MOTIONS",
    "ROOM_OBJECTS",
    "SEED_STRIDE",
    "FlowSetSummary",
    "Render",
    "Scene",
    "SyntheticSequence",
    "car_motion",
    "check_out",
    "default_intrinsics",
    "flow_mask",
    "flow_pair",
    "flow_sequence",
    "generate",
    "generate_flow",
    "handheld_motion",
    "make_sequence",
    "optical_flow",
    "pixel_rays",
    "render",
    "room_scene",
    "street_scene",
    "to_uint8",
    "write_kitti_sequence",
    "write_tum_sequence",
]
