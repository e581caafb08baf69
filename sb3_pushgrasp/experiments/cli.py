"""The ``sb3-pushgrasp`` command line (also ``python -m sb3_pushgrasp``)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

import numpy as np

__all__ = ["main"]


class UsageError(Exception):
    """A bad argument: printed as one line, exit status 2."""


def _scene(args: argparse.Namespace) -> int:
    import cv2

    from sb3_pushgrasp.experiments.pictures import scene_picture
    from sb3_pushgrasp.profiles import get_profile
    from sb3_pushgrasp.sim.scenes import generate_scene
    from sb3_pushgrasp.sim.tabletop import Tabletop

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise UsageError(f"cannot write {args.out!r}: folder {folder!r} does not exist or is not writable")
    profile = get_profile(args.profile)
    rng = np.random.default_rng(args.seed)
    spec = generate_scene(args.scenario, rng, num_objects=args.num_objects)
    with Tabletop(args.rig, profile.heightmap_size, profile.camera_image_size) as table:
        kept = table.load_scene(spec)
        heightmap, images = table.observe()
        picture = scene_picture(images, heightmap)
    if not cv2.imwrite(args.out, picture[..., ::-1]):
        raise UsageError(f"cannot write {args.out!r}: OpenCV could not encode a PNG there")
    seen = float(heightmap.seen.mean())
    print(f"{args.scenario} scene, seed {args.seed}: {len(kept)} of {len(spec.objects)} objects in the workspace; "
          f"{args.rig} rig ({len(images)} camera(s), {profile.camera_image_size[0]}x{profile.camera_image_size[1]}) "
          f"-> {profile.heightmap_size}x{profile.heightmap_size} heightmap, {seen:.1%} of pixels seen; wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-pushgrasp", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    scene = commands.add_parser("scene", help="build a scene and picture what the robot sees")
    scene.add_argument("--scenario", default="random",
                       help="random, gathering, covering, a mix like 3U+3K, or a scene file (default: random)")
    scene.add_argument("--rig", default="dual", choices=["dual", "single", "top"], help="camera rig (default: dual)")
    scene.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    scene.add_argument("--num-objects", type=int, default=10, help="objects for generated scenarios (default: 10)")
    scene.add_argument("--profile", default="paper", choices=["paper", "fast"],
                       help="paper: 640x480 cameras -> 224x224 heightmap; fast: 320x240 -> 112x112 (default: paper)")
    scene.add_argument("--out", default="scene.png", help="PNG to write (default: scene.png)")
    scene.set_defaults(handler=_scene)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; bad input prints one line and returns 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except (UsageError, ValueError) as error:
        print(f"sb3-pushgrasp {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
