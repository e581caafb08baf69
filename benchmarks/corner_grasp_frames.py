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
from PIL import Image, ImageDraw

from sb3_pushgrasp.sim.cameras import CameraConfig, capture
from sb3_pushgrasp.sim.panda import FINGER_JOINTS
from sb3_pushgrasp.sim.primitives import grasp
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop

PITCH = 0.0405  # metres between neighbouring cube centres: 4 cm cubes, 0.5 mm gaps
CENTRE = (0.5, 0.0)
CORNER = (CENTRE[0] + PITCH, CENTRE[1] + PITCH)
FRAMES, COLUMNS, TILE = 8, 4, (320, 240)


def build_block(world: Tabletop) -> None:
    """The nine cubes, each its own colour so that the gaps show."""
    world.load_scene(SceneSpec((), "empty"))
    offsets = [(i * PITCH, j * PITCH) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    for k, (dx, dy) in enumerate(offsets):
        body = world.add_object(f"cube{k}", "cube", CENTRE[0] + dx, CENTRE[1] + dy)
        world.sim.client.changeVisualShape(body, -1, rgbaColor=[0.1 + 0.4 * (k % 3), 0.1 + 0.4 * (k // 3), 0.5, 1.0])


def grasp_corner(world: Tabletop, degrees: float, frames: list | None = None) -> str:
    """Grasp the corner cube with the fingers closing along ``degrees``; a line saying what happened.
    With ``frames``, appends a side view and its label every 4 physics steps."""
    angle, (x, y) = math.radians(degrees), CORNER
    view = np.array([-math.sin(angle), math.cos(angle)])  # along the pads' faces
    side = CameraConfig(position=(x - 0.30 * view[0], y - 0.30 * view[1], 0.08), target=(x, y, 0.04), fov_deg=24.0,
                        image_size=TILE, name="side")
    robot, deepest = world.robot, [0.0]

    def watch() -> None:
        for finger in FINGER_JOINTS:
            deepest[0] = max(deepest[0], robot._finger_touch(finger)[2])
        frames.append((capture(world.sim, side).rgb, f"step {len(frames) * 4 + 4}  opening "
                       f"{robot.finger_opening() * 1e3:.1f} mm  penetration {deepest[0] * 1e3:.2f} mm"))

    before = {name: world.sim.pose(name)[0][:2].copy() for name in world.object_names}
    if frames is None:
        result = grasp(robot, x, y, 0.02, angle, contact=world.contact)
    else:
        with world.sim.watching(watch, every=4):
            result = grasp(robot, x, y, 0.02, angle, contact=world.contact)
    moved = [float(np.linalg.norm(world.sim.pose(name)[0][:2] - xy)) * 1e3 for name, xy in before.items()
             if name in world.object_names]
    outcome = f"held {result.object_name}" if result.success else f"not held ({result.reason})"
    return f"{degrees:5.1f} deg: {outcome}; neighbours moved {min(moved):.1f}-{max(moved):.1f} mm"


def tile(frames: list, path: str) -> None:
    """``FRAMES`` evenly spaced frames, ``COLUMNS`` a row, each labelled under it, to the PNG ``path``."""
    picks = np.linspace(0, len(frames) - 1, FRAMES).round().astype(int)
    width, height = TILE[0], TILE[1] + 20
    canvas = Image.new("RGB", (width * COLUMNS, height * (FRAMES // COLUMNS) + 24), "white")
    draw = ImageDraw.Draw(canvas)
    draw.text((6, 6), "Corner cube of the 3 x 3 block (0.5 mm gaps), fingers closing at 135 deg, seen along the "
              "pads; 4 physics steps = 1/60 s", fill="black")
    for slot, index in enumerate(picks):
        image, label = frames[index]
        left, top = (slot % COLUMNS) * width, 24 + (slot // COLUMNS) * height
        canvas.paste(Image.fromarray(np.asarray(image)[..., :3].astype(np.uint8)), (left, top))
        draw.text((left + 6, top + TILE[1] + 4), label, fill="black")
    canvas.save(path)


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
    tile(frames, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
