"""Every catalogue shape alone on the table, grasped at every rotation where it fits the opening.

Not a speed benchmark: what the hand can do, over more places and yaws than the default tests
(``sim.lone_grasps.sweep``: the centroid's 4 mm pixel, 3 cm under the top, each of the 16
rotations that leaves 5 mm to each open pad). Prints per shape the grasps held, the deepest pad
penetration and largest pad force of any close, the median physics steps per grasp, and the
failures as ``(place, yaw in degrees, rotation, reason)``.

    .venv/bin/python benchmarks/lone_grasps.py [--shapes cube triangle ...]
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections import defaultdict

from sb3_pushgrasp.sim.lone_grasps import sweep
from sb3_pushgrasp.sim.objects import ALL_SHAPES
from sb3_pushgrasp.sim.tabletop import Tabletop
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, HeightmapGrid

PLACES = ((0.5, 0.0), (0.36, -0.15), (0.64, 0.15))  # the middle and two opposite corners of the workspace
YAWS_DEG = (0.0, 20.0, 45.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", nargs="+", choices=list(ALL_SHAPES), default=list(ALL_SHAPES))
    args = parser.parse_args()
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48), arm_visuals=False) as world:
        results = sweep(world, args.shapes, PLACES, [math.radians(y) for y in YAWS_DEG],
                        grid=HeightmapGrid(DEFAULT_BOUNDS, 112))
    by_shape = defaultdict(list)
    for result in results:
        by_shape[result.shape].append(result)
    for shape, tries in by_shape.items():
        failed = [(r.place, round(math.degrees(r.yaw)), r.rotation, r.reason) for r in tries if not r.success]
        print(f"{shape}: {sum(r.success for r in tries)}/{len(tries)} held, penetration <= "
              f"{max(r.penetration for r in tries) * 1e3:.2f} mm, pad force <= {max(r.peak_force for r in tries):.0f} N, "
              f"{statistics.median(r.steps for r in tries):.0f} physics steps per grasp; failed: {failed}")
    held = sum(r.success for r in results)
    print(f"all: {held}/{len(results)} held ({100 * held / len(results):.1f} %), penetration <= "
          f"{max(r.penetration for r in results) * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
