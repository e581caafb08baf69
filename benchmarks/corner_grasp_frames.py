"""Frames of a diagonal grasp of a corner cube in the challenging suite's 3 x 3 cube block.

Not a speed benchmark: the picture behind a result. Grasp only clears the block without a push
(docs/results.md, issue 28); this shows how. The block is ``01_cube_block_3x3.txt`` without its
jitter (nine 4 cm cubes, 0.5 mm apart). Grasps at the corner cube at 0, 45, 90 and 135 degrees
through ``sim.primitives.grasp`` are printed (held or why not, and how far each neighbour moved);
the one at 135 degrees, whose fingers descend outside the block and close on the cube's two outer
vertical edges, is drawn in eight frames from the side, seen along the pads' faces: physics step,
opening between the pads, deepest pad penetration so far.

    .venv/bin/python benchmarks/corner_grasp_frames.py [--out docs/corner_grasp_frames.png]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from frames import grasp_side_frames, save_frame_rows

from sb3_pushgrasp.sim.primitives import grasp
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop

PITCH = 0.0405  # metres between neighbouring cube centres: 4 cm cubes, 0.5 mm gaps
CENTRE = (0.5, 0.0)
CORNER = (CENTRE[0] + PITCH, CENTRE[1] + PITCH)
GRASP_HEIGHT = 0.02  # metres: the target between the fingertips, half-way up the cubes
FRAMES = 8


def build_block(world: Tabletop) -> None:
    """The nine cubes, each its own colour so that the gaps show."""
    world.load_scene(SceneSpec((), "empty"))
    offsets = [(i * PITCH, j * PITCH) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    for k, (dx, dy) in enumerate(offsets):
        body = world.add_object(f"cube{k}", "cube", CENTRE[0] + dx, CENTRE[1] + dy)
        world.sim.client.changeVisualShape(body, -1, rgbaColor=[0.1 + 0.4 * (k % 3), 0.1 + 0.4 * (k // 3), 0.5, 1.0])


def grasp_corner(world: Tabletop, degrees: float, frames: list | None = None) -> str:
    """Grasp the corner cube with the fingers closing along ``degrees``; a line saying what happened.
    With ``frames``, extends it with :data:`FRAMES` side views of the grasp."""
    x, y = CORNER
    before = {name: world.sim.pose(name)[0][:2].copy() for name in world.object_names}
    if frames is None:
        result = grasp(world.robot, x, y, GRASP_HEIGHT, math.radians(degrees), contact=world.contact)
    else:
        views, result = grasp_side_frames(world, x, y, GRASP_HEIGHT, math.radians(degrees), FRAMES, flip=True)  # from outside
        frames.extend(views)
    moved = [float(np.linalg.norm(world.sim.pose(name)[0][:2] - xy)) * 1e3 for name, xy in before.items()
             if name in world.object_names]
    outcome = f"held {result.object_name}" if result.success else f"not held ({result.reason})"
    return f"{degrees:5.1f} deg: {outcome}; neighbours moved {min(moved):.1f}-{max(moved):.1f} mm"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/corner_grasp_frames.png")
    args = parser.parse_args()
    frames: list = []
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48)) as world:
        for degrees in (0.0, 45.0, 90.0):
            build_block(world)
            print(grasp_corner(world, degrees))
        build_block(world)
        print(grasp_corner(world, 135.0, frames))
    half = FRAMES // 2
    rows = [("fingers closing at 135 deg: the descent, outside the block", frames[:half]),
            ("the close onto the cube's outer edges, then the lift", frames[half:])]
    save_frame_rows(rows, args.out, "Corner cube of the 3 x 3 block (0.5 mm gaps), seen along the pads; "
                    "4 physics steps = 1/60 s", (2.6, 2.9))


if __name__ == "__main__":
    main()
