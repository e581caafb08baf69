"""Env steps: physics steps per action, seconds per action, bytes per observation.

Random actions on occupied pixels (a random primitive and rotation at a random pixel higher than
1 cm) of random 10-object scenes; resets are not timed or counted.

- ``python benchmarks/bench_env.py [--profiles fast paper] [--steps N]``: per profile, the median
  and range of ``stepSimulation`` calls per action (deterministic for a seed), seconds per action,
  bytes per observation.
- ``python benchmarks/bench_env.py --against REF [--pairs N] [--block K]``: this tree's env against
  ``REF``'s (its package exported and renamed, as ``pair_inference.py`` does), fast profile, in one
  process: each pair times K env steps in each env (resets not counted), back to back, each going
  first in every other pair; the speed-up is the median over pairs of the ratio of their step
  seconds (this CPU's speed drifts by up to 3x within minutes). Both envs count their
  ``stepSimulation`` calls.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np
from common import RENAMED, Clock, export_package

class CountedEnv:
    """A fast- or paper-profile ``PushGraspEnv`` of a package, counting physics steps per action."""

    def __init__(self, package: str, profile_name: str, seed: int) -> None:
        profiles = importlib.import_module(f"{package}.profiles")
        envs = importlib.import_module(f"{package}.envs.push_grasp_env")
        profile = profiles.PROFILES[profile_name]
        self.occupied_height = envs.OCCUPIED_HEIGHT
        self.env = envs.PushGraspEnv(heightmap_size=profile.heightmap_size, camera_image_size=profile.camera_image_size)
        self.rng = np.random.default_rng(seed)
        self.calls = 0
        client = self.env.world.sim.client
        self._step_simulation = client.stepSimulation
        self.env.reset(seed=int(self.rng.integers(1 << 30)))
        self.per_action: list[int] = []
        self.seconds: list[float] = []

    def _count(self) -> None:
        self.calls += 1
        self._step_simulation()

    def occupied_action(self) -> int:
        """A random primitive and rotation at a random pixel higher than 1 cm (any pixel if none)."""
        env, rng = self.env, self.rng
        rows, cols = np.nonzero(env.heightmap.height > self.occupied_height)
        if len(rows) == 0:
            return int(rng.integers(env.action_space.n))
        k = int(rng.integers(len(rows)))
        codec = env.codec
        return codec.encode(int(rng.integers(len(codec.primitives))), int(rng.integers(codec.num_rotations)),
                            rows[k], cols[k])

    def act(self, actions: int = 1) -> None:
        """``actions`` steps of the env (a reset after an episode's end is neither timed nor counted)."""
        for _ in range(actions):
            action = self.occupied_action()
            client = self.env.world.sim.client  # the world is rebuilt at resets; the client stays
            client.stepSimulation = self._count
            before = self.calls
            clock = Clock()
            _, _, terminated, truncated, _ = self.env.step(action)
            self.seconds.append(clock.split())
            self.per_action.append(self.calls - before)
            del client.stepSimulation
            if terminated or truncated:
                self.env.reset(seed=int(self.rng.integers(1 << 30)))


def describe(name: str, counted: CountedEnv) -> str:
    calls = counted.per_action
    return (f"{name}: stepSimulation per action median {statistics.median(calls):.0f} (range {min(calls)}-{max(calls)}), "
            f"{statistics.median(counted.seconds):.3f} s per action (median of {len(calls)})")


def single(profiles: list[str], steps: int, seed: int) -> None:
    for profile in profiles:
        counted = CountedEnv("sb3_pushgrasp", profile, seed)
        counted.act(steps)
        obs = counted.env._observation()
        nbytes = sum(value.nbytes for value in obs.values())
        print(describe(profile, counted) + f"; {nbytes} bytes per observation, action space {counted.env.action_space.n}")
        counted.env.close()


def paired_step_times(envs: dict[str, CountedEnv], pairs: int, block: int) -> dict[str, list[float]]:
    """Per pair, the seconds of ``block`` env steps in each env (resets between episodes are not
    counted), the envs one right after the other, every other pair in reverse order."""
    for counted in envs.values():
        counted.act(1)  # warm-up
    times: dict[str, list[float]] = {name: [] for name in envs}
    for index in range(pairs):
        for name, counted in list(envs.items())[::1 if index % 2 == 0 else -1]:
            counted.act(block)
            times[name].append(sum(counted.seconds[-block:]))
    return times


def against(ref: str, pairs: int, block: int, seed: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        export_package(ref, Path(folder))
        sys.path.insert(0, folder)
        envs = {"this tree": CountedEnv("sb3_pushgrasp", "fast", seed), ref: CountedEnv(RENAMED, "fast", seed)}
        times = paired_step_times(envs, pairs, block)
        for name, counted in envs.items():
            print(describe(name, counted))
        ratios = sorted(old / new for new, old in zip(times["this tree"], times[ref], strict=True))
        print(f"fast env, {block} actions a side per pair: speed-up {statistics.median(ratios):.2f}x "
              f"(median of {pairs} pairs, {ratios[0]:.2f}-{ratios[-1]:.2f}x); all {pairs * block} steps: "
              f"{sum(times[ref]):.1f} s against {sum(times['this tree']):.1f} s "
              f"({sum(times[ref]) / sum(times['this tree']):.2f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profiles", nargs="+", choices=["fast", "paper"], default=["fast", "paper"])
    parser.add_argument("--steps", type=int, default=60, help="actions per profile (without --against)")
    parser.add_argument("--against", help="a commit, branch or tag to compare the fast env with")
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--block", type=int, default=3, help="actions a side per pair (with --against)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.against:
        against(args.against, args.pairs, args.block, args.seed)
    else:
        single(args.profiles, args.steps, args.seed)


if __name__ == "__main__":
    main()
