"""`dvo synth`: render a synthetic dataset in the KITTI or TUM layout, or flow pairs in the FlyingChairs one.

    dvo synth --out data/synthetic/kitti --layout kitti --sequences 3 --frames 300 --size 64x192 \\
        --seed 0 --motion car [--textureless-fraction 0.1] [--force | --resume]
    dvo synth --flow --out data/synthetic/chairs --pairs 1000 --size 384x512 --seed 0 --motion car \\
        [--gap 2] [--force]

`--flow` writes `data/NNNNN_img1.ppm`, `_img2.ppm`, `_flow.flo` (exact flow) and
`FlyingChairs_train_val.txt` (the last 10 % val) instead of sequences; `--layout`, `--sequences` and
`--frames` do not apply to it. Both forms refuse an `--out` that is a file, or a non-empty folder unless
`--force` (a dataset root named by mistake keeps its poses), and delete nothing. `--resume` continues a
render of sequences that was stopped part way (the same options: a changed one is refused).
"""

from __future__ import annotations

import argparse
import time

from dvo.cli.arguments import fraction, non_negative_int, parse_size, positive_int
from dvo.errors import ConfigError
from dvo.render import LAYOUTS, MOTIONS, generate, generate_flow

DEFAULT_PAIRS = 100
MIN_FRAMES = 2  # a sequence's first relative pose


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="dataset root to write")
    parser.add_argument("--layout", choices=LAYOUTS, default="kitti", help="on-disk layout to mimic")
    parser.add_argument("--sequences", type=positive_int, default=3, help="number of sequences")
    parser.add_argument("--frames", type=sequence_frames, default=300, help="frames per sequence (at least 2)")
    parser.add_argument("--size", type=parse_size, default=(64, 192), help="image size HxW")
    parser.add_argument("--seed", type=non_negative_int, default=0, help="seed of everything random (>= 0)")
    parser.add_argument("--motion", choices=sorted(MOTIONS), default="car",
                        help="car: street scene, 10 Hz; handheld: room, 30 Hz, abrupt jumps")
    parser.add_argument("--room-objects", type=int, default=None,
                        help="furniture boxes of each hand-held room (default 14), sequences and flow pairs")
    parser.add_argument("--textureless-fraction", type=fraction, default=0.0,
                        help="share of each sequence (one stretch) rendered in flat colours")
    parser.add_argument("--render-step", type=positive_int, default=1,
                        help="write every k-th of the --frames only (what --frame-step k reads), at 1/k the time")
    flow = parser.add_argument_group("flow pairs (FlyingChairs layout)")
    flow.add_argument("--flow", action="store_true", help="write image pairs with their exact optical flow")
    flow.add_argument("--pairs", type=positive_int, default=DEFAULT_PAIRS, help="number of pairs")
    flow.add_argument("--gap", type=positive_int, default=1, help="frames between the two images of a pair")
    parser.add_argument("--force", action="store_true",
                        help="write into a non-empty --out (replacing same-named files; nothing is deleted)")
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted render into --out with the same options: keep the "
                             "sequences it finished, render the others")


def sequence_frames(text: str) -> int:
    """A number of frames a sequence can be trained and scored on: at least 2 (one relative pose)."""
    frames = positive_int(text)
    if frames < MIN_FRAMES:
        raise argparse.ArgumentTypeError(f"a sequence needs at least {MIN_FRAMES} frames (one motion), got {text}")
    return frames


def _flow(args: argparse.Namespace) -> None:
    for option, value in (("--textureless-fraction", args.textureless_fraction), ("--resume", args.resume),
                          ("--render-step", args.render_step > 1)):
        if value:
            raise ConfigError(f"{option} applies to sequences, not to --flow pairs")
    start = time.perf_counter()
    summary = generate_flow(args.out, args.pairs, args.size, args.seed, args.motion, args.gap, args.force,
                            args.room_objects)
    print(f"dvo synth: wrote {summary.pairs} flow pairs ({summary.pairs - summary.val} train, {summary.val} val; "
          f"{summary.skipped} skipped) of {args.size[0]}x{args.size[1]} to {args.out}, flow mean "
          f"{summary.mean_flow:.1f} px, max {summary.max_flow:.1f} px, in {time.perf_counter() - start:.1f} s")


def run(args: argparse.Namespace) -> int:
    if args.flow:
        _flow(args)
        return 0
    if -(-args.frames // args.render_step) < MIN_FRAMES:
        raise ConfigError(f"--frames {args.frames} --render-step {args.render_step} writes "
                          f"{-(-args.frames // args.render_step)} frame a sequence: it needs at least {MIN_FRAMES}")
    start = time.perf_counter()
    folders = generate(args.out, args.layout, args.sequences, args.frames, args.size, args.seed, args.motion,
                       args.textureless_fraction, force=args.force, room_objects=args.room_objects,
                       resume=args.resume, render_step=args.render_step)
    written = -(-args.frames // args.render_step)
    print(f"dvo synth: wrote {len(folders)} sequences x {written} frames ({args.layout} layout) to {args.out}"
          f" in {time.perf_counter() - start:.1f} s")
    return 0
