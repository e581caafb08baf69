"""Time a grasp, a push and one capture + fusion at the paper and fast profiles.

Run: ``python benchmarks/bench_tabletop.py [--repeats N]``. Prints median seconds per operation
on a random 10-object scene and the primitive + capture + fusion totals against the targets
(paper <= 1.0 s, fast <= 0.5 s on a 2-core CPU).
"""

from __future__ import annotations

import argparse
import math
import statistics

import numpy as np

from common import seconds_of  # the scripts sit side by side in benchmarks/
from sb3_pushgrasp.profiles import PROFILES
from sb3_pushgrasp.sim.primitives import grasp, push
from sb3_pushgrasp.sim.scenes import generate_scene
from sb3_pushgrasp.sim.tabletop import Tabletop

TARGETS = {"paper": 1.0, "fast": 0.5}


def _object_target(world: Tabletop, rng: np.random.Generator) -> tuple[float, float, float]:
    names = world.sim.object_names
    name = names[int(rng.integers(len(names)))]
    low, high = world.sim.aabb(name)
    x, y = np.clip((low[:2] + high[:2]) / 2, [0.28, -0.22], [0.72, 0.22])
    return float(x), float(y), float(max(high[2] - 0.03, 0.005))


def bench_profile(name: str, repeats: int, seed: int) -> dict[str, float]:
    profile = PROFILES[name]
    rng = np.random.default_rng(seed)
    times: dict[str, list[float]] = {"capture+fusion": [], "grasp": [], "push": []}
    with Tabletop("dual", profile.heightmap_size, profile.camera_image_size) as world:
        world.observe()  # warm-up
        for _ in range(repeats):
            world.load_scene(generate_scene("random", rng, num_objects=10))
            times["capture+fusion"].append(seconds_of(world.observe))
            x, y, z = _object_target(world, rng)
            times["grasp"].append(seconds_of(grasp, world.robot, x, y, z, float(rng.uniform(0, math.pi))))
            if world.sim.object_names:
                x, y, _ = _object_target(world, rng)
                times["push"].append(seconds_of(push, world.robot, x, y, 0.01, float(rng.uniform(0, 2 * math.pi))))
    return {key: statistics.median(values) for key, values in times.items() if values}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for name in ("paper", "fast"):
        result = bench_profile(name, args.repeats, args.seed)
        profile = PROFILES[name]
        size = profile.camera_image_size
        line = ", ".join(f"{key} {value:.3f} s" for key, value in result.items())
        worst = max(result["grasp"], result["push"]) + result["capture+fusion"]
        verdict = "meets" if worst <= TARGETS[name] else "MISSES"
        print(f"{name}: 2 x {size[0]}x{size[1]} -> {profile.heightmap_size}^2: {line}; "
              f"slowest primitive + capture + fusion {worst:.3f} s ({verdict} target {TARGETS[name]} s)")


if __name__ == "__main__":
    main()
