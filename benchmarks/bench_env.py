"""Env steps per second (random actions; random actions on occupied pixels) and bytes per observation.

Run: ``python benchmarks/bench_env.py [--steps N]`` for the paper profile (224^2 from 2 x 640x480,
16 rotations) and the fast profile (112^2 from 2 x 320x240, 16 rotations). Resets are not timed.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import sb3_pushgrasp  # noqa: F401  (registers PushGrasp-v0)
from sb3_pushgrasp.profiles import PROFILES


def occupied_action(env: gym.Env, rng: np.random.Generator) -> int:
    """A random primitive and rotation at a random pixel higher than 1 cm (any pixel if none)."""
    base = env.unwrapped
    rows, cols = np.nonzero(base.heightmap.height > 0.01)
    if len(rows) == 0:
        return int(rng.integers(base.action_space.n))
    k = int(rng.integers(len(rows)))
    codec = base.codec
    return codec.encode(int(rng.integers(len(codec.primitives))), int(rng.integers(codec.num_rotations)), rows[k], cols[k])


def steps_per_second(env: gym.Env, steps: int, rng: np.random.Generator, on_objects: bool) -> float:
    env.reset(seed=int(rng.integers(1 << 30)))
    elapsed = 0.0
    for _ in range(steps):
        action = occupied_action(env, rng) if on_objects else int(rng.integers(env.action_space.n))
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        elapsed += time.perf_counter() - start
        if terminated or truncated:
            env.reset(seed=int(rng.integers(1 << 30)))
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for name in ("paper", "fast"):
        profile = PROFILES[name]
        env = gym.make("PushGrasp-v0", heightmap_size=profile.heightmap_size, camera_image_size=profile.camera_image_size)
        rng = np.random.default_rng(args.seed)
        uniform = steps_per_second(env, args.steps, rng, on_objects=False)
        occupied = steps_per_second(env, args.steps, rng, on_objects=True)
        obs, _ = env.reset(seed=0)
        nbytes = sum(value.nbytes for value in obs.values())
        print(f"{name}: {uniform:.2f} steps/s random actions, {occupied:.2f} steps/s random actions on occupied pixels, "
              f"{nbytes} bytes per observation ({nbytes / 1024:.0f} KiB), action space {env.action_space.n}")
        env.close()


if __name__ == "__main__":
    main()
