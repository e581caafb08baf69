"""Grasp access after one exploring push (Danielczuk et al. 2018's measure): on slot scenes, how
often can some grasp hold a bar right after one push chosen by an exploration rule?

Each push is made from the scene as drawn (``reset(seed=episode)``); then up to ``--tries`` of the
slot oracle's grasp candidates over bars (``oracles._targeted_grasp_candidates``, the hand's pads
first) are tried, each from the pushed world restored, until one holds a bar. Loose objects in slot
scenes are never bars, so a held bar is one the push freed (grasping alone holds none: the slot
proof, docs/results/slot/). The push goes through ``PushGraspGain-v0``'s reward, so each line also
says how many of the pushes that freed a bar the project's reward paid (a graspability gain of at
least ``min_gain``; the others earn -0.1 and no future value), with their gains.

``python benchmarks/push_access.py beside shear [--episodes 8] [--pushes 4] [--tries 12]``, fast
profile (112 x 112, 16 rotations); about 8 minutes a rule on one core.
"""

from __future__ import annotations

import argparse
import collections
import time

import gymnasium as gym
import numpy as np
import sb3_pushgrasp  # noqa: F401  (the env ids)
from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv
from sb3_pushgrasp.experiments.oracles import _targeted_grasp_candidates
from sb3_pushgrasp.exploration import exploring_push
from sb3_pushgrasp.sim.scene_spec import object_shape


def push_of(rule: str, observation: dict) -> tuple[int, int]:
    """``(rotation, flat pixel)`` of the rule's exploring push (``exploration.exploring_push``)."""
    push = exploring_push(observation["height"][0], 16, rule, color=observation["color"])
    if push is None:
        raise RuntimeError("no push start beside an object: the slot scene has no objects")
    return push


def bar_held_after(env: PushGraspEnv, observation: dict, tries: int, counts: collections.Counter) -> bool:
    """Whether one of the first ``tries`` bar grasps holds, each from the world as it is now."""
    pushed = env.save_state()
    try:
        bars = [a for a, name in _targeted_grasp_candidates(env, observation["height"][0]) if object_shape(name) == "bar"]
        for action in bars[:tries]:
            env.restore_state(pushed)
            counts["grasps tried"] += 1
            if env.step(action)[4]["grasp_success"]:
                return True
        return False
    finally:
        env.discard_state(pushed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rules", nargs="+", choices=["beside", "shear"])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--pushes", type=int, default=4, help="pushes tried per scene, each from the scene as drawn")
    parser.add_argument("--tries", type=int, default=12, help="bar grasps tried after a push, at most")
    args = parser.parse_args()
    rewarded = gym.make("PushGraspGain-v0", heightmap_size=112, camera_image_size=(320, 240), num_rotations=16,
                        scenario="slot")
    env = rewarded.unwrapped
    for rule in args.rules:
        np.random.seed(1)
        counts, start, freeing_gains = collections.Counter(), time.perf_counter(), []
        for episode in range(args.episodes):
            for _ in range(args.pushes):
                observation, _ = rewarded.reset(seed=episode)
                rotation, pixel = push_of(rule, observation)
                observation, _, _, _, info = rewarded.step(env.codec.encode("push", rotation, *divmod(pixel, 112)))
                counts["pushes"] += 1
                if info["objects_out_step"]:
                    counts["pushed off the table"] += 1  # a body left: PyBullet cannot restore the world
                    continue
                freed = bar_held_after(env, observation, args.tries, counts)
                counts["bar held after"] += freed
                counts["paid"] += not info["no_future_value"]
                if freed:
                    counts["freed a bar and paid"] += not info["no_future_value"]
                    freeing_gains.append(round(info["graspability_gain"], 4))
        print(f"slot, {rule}: a bar held after {counts['bar held after']} of {counts['pushes']} pushes; "
              f"{dict(counts)}; the freeing pushes' gains {sorted(freeing_gains)}; {time.perf_counter() - start:.0f} s")
    rewarded.close()


if __name__ == "__main__":
    main()
