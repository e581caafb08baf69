"""Frames of the hand's close from the side: a lone cylinder, and a grasp stopped at a packed row.

Not a speed benchmark: a picture to look at whenever the hand's motion or contacts change. Each
row is one grasp through ``sim.primitives.grasp``, seen along the finger pads' faces (the fingers
close left-right in the picture), from the first physics step near the object to the end of the
lift; under each frame, the physics step, the opening between the pads and the deepest pad
penetration so far.

    .venv/bin/python benchmarks/close_frames.py [--out docs/close_frames.png]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from frames import grasp_side_frames, save_frame_rows

from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop

FRAMES = 8
CUBE, GAP = 0.04, 0.001


def record(world: Tabletop, x: float, y: float, z: float) -> list[tuple[np.ndarray, str]]:
    """Grasp at (x, y, z) with the fingers closing along world y; :data:`FRAMES` side frames."""
    frames, result = grasp_side_frames(world, x, y, z, math.pi / 2, FRAMES)
    print(f"{result.reason or 'held ' + str(result.object_name)}: {result.steps} physics steps, grip {result.grip}")
    return frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/close_frames.png")
    args = parser.parse_args()
    rows = []
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48)) as world:
        world.load_scene(SceneSpec((), "empty"))
        world.add_object("cylinder", "cylinder", 0.5, 0.006)  # 6 mm off the hand's centre: the fingers centre it
        rows.append(("lone 4 cm cylinder, 6 mm off centre: held", record(world, 0.5, 0.0, 0.01)))
        world.load_scene(SceneSpec((), "empty"))
        for k in range(5):
            world.add_object(f"cube{k}", "cube", 0.5, (k - 2) * (CUBE + GAP))
        rows.append(("middle cube of a packed row (1 mm gaps), closing along the row: stopped", record(world, 0.5, 0.0, 0.01)))
    save_frame_rows(rows, args.out, "The Franka Hand's close seen from the side (fingers close left-right), "
                    "4 physics steps = 1/60 s apart", (2.6, 2.9))


if __name__ == "__main__":
    main()
