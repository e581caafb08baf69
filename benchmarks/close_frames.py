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
from frames import save_frame_rows

from sb3_pushgrasp.sim.cameras import CameraConfig, capture
from sb3_pushgrasp.sim.panda import FINGER_JOINTS
from sb3_pushgrasp.sim.primitives import grasp
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop

FRAMES = 8
CUBE, GAP = 0.04, 0.001


def record(world: Tabletop, x: float, y: float, z: float) -> list[tuple[np.ndarray, str]]:
    """Grasp at (x, y, z) with the fingers closing along world y; side frames after every 4 steps."""
    side = CameraConfig(position=(x - 0.30, y, 0.07), target=(x, y, 0.045), fov_deg=22.0, image_size=(320, 240),
                        name="side")
    robot, frames = world.robot, []
    deepest = [0.0]

    def watch() -> None:
        for finger in FINGER_JOINTS:
            deepest[0] = max(deepest[0], robot._finger_touch(finger)[2])
        label = (f"step {len(frames) * 4 + 4}\nopening {robot.finger_opening() * 1e3:.1f} mm\n"
                 f"penetration {deepest[0] * 1e3:.2f} mm")
        frames.append((capture(world.sim, side).rgb, label))

    with world.sim.watching(watch, every=4):
        result = grasp(robot, x, y, z, math.pi / 2, contact=world.contact)
    print(f"{result.reason or 'held ' + str(result.object_name)}: {result.steps} physics steps, grip {result.grip}")
    picks = np.linspace(0, len(frames) - 1, FRAMES).round().astype(int)
    return [frames[k] for k in picks]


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
