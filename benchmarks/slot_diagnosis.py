"""Which half of push-then-grasp a trained model misses on the slot family (issue 46).

- ``after-push MODEL``: each of the slot proof's push-and-grasp plans (docs/results/slot/
  push_grasp.jsonl, 8 files as written and jittered) is replayed up to its first push, the one that
  frees a bar; then the model acts (the protocol: greedy through the failure memory, its own push
  rule) for up to ``--actions`` actions. Counts the bars it grasps.
- ``shear-rule MODEL``: the protocol on the slot files (3 episodes each), except that where the
  memory's push rule applies (``push_after`` refused grasps in an unchanged scene) the push is the
  model's best untried one among the boundary-shear candidates (``exploration.shear_candidates``).
- ``local-forget MODEL``: the protocol on the slot files (3 episodes each), except that a change of
  the scene forgets only the masks of actions within ``REACH`` (5 cm: the open pads' half-span and
  a pad) of a pixel whose height moved; a grasp refused at a fixed rail stays masked while the bars
  beyond its reach move.

``python benchmarks/slot_diagnosis.py after-push|shear-rule|local-forget MODEL``: its env from the run.json beside
the model; a few minutes on one core.
"""

from __future__ import annotations

import argparse
import collections
import json
import os

import numpy as np
from scipy.ndimage import maximum_filter
from sb3_pushgrasp.experiments.evaluate import env_settings, load_model, run_episodes, summarize
from sb3_pushgrasp.experiments.failure_memory import GreedyActor
from sb3_pushgrasp.experiments.train import make_env
from sb3_pushgrasp.exploration import shear_candidates
from sb3_pushgrasp.failure_memory import FailureMemory
from sb3_pushgrasp.sim.scene_files import read_scene_file
from sb3_pushgrasp.sim.scenes import jitter_scene
from sb3_pushgrasp.sim.slot_scenes import SLOT_DIR, slot_suite
from sb3_pushgrasp.vision.change import CHANGE_HEIGHT

PLANS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "results", "slot",
                     "push_grasp.jsonl")
REACH = 0.05  # metres: a change this close to an action's pixel forgets its mask (local-forget)


class ShearRuleActor(GreedyActor):
    """The protocol's actor whose push rule picks among boundary-shear candidates (best Q, untried)."""

    def __init__(self, model, env, push_after: int) -> None:
        super().__init__(model, env, True, push_after)
        self.resolution = env.unwrapped.world.grid.resolution
        self.rule_pushes = 0

    def __call__(self, observation: dict[str, np.ndarray]) -> int:
        memory = self.memory
        q = np.asarray(self.model.policy.q_maps(observation))
        actions, (masked, height, last, refused) = memory.choose_batch(q[None], np.asarray(observation["height"])[None],
                                                                       memory.state)
        if refused[0] >= memory.push_after:
            best, best_q = None, -np.inf
            for rotation, pixel in shear_candidates(observation["height"][0], observation["color"], memory.shape[1],
                                                    self.resolution):
                index = np.ravel_multi_index((0, rotation, *divmod(pixel, memory.shape[2])), memory.shape)
                if not masked[0].reshape(-1)[index] and q.reshape(-1)[index] > best_q:
                    best, best_q = index, q.reshape(-1)[index]
            if best is not None:
                actions[0], last[0] = best, best
                self.rule_pushes += 1
        memory.state = (masked, height, last, refused)
        return int(actions[0])


def after_push(model, env, actions: int) -> None:
    codec, counts = env.unwrapped.codec, collections.Counter()
    with open(PLANS, encoding="utf-8") as file:
        plans = [json.loads(line) for line in file]
    for plan in plans:
        spec = read_scene_file(os.path.join(SLOT_DIR, plan["file"]))
        if plan["repeat"]:
            spec = jitter_scene(spec, np.random.default_rng(1_000_000 + plan["repeat"]))  # as the proof jittered it
        observation, _ = env.reset(seed=0, options={"scene": spec})
        primitives = [codec.decode(a).primitive for a in plan["actions"]]
        first_push = primitives.index("push")
        for action in plan["actions"][:first_push + 1]:
            observation, *_ = env.step(action)
        actor = GreedyActor(model, env, True, getattr(model, "training_memory", None) or None)
        actor.reset()
        bars = 0
        for _ in range(actions):
            observation, _, terminated, truncated, info = env.step(actor(observation))
            counts["pushes" if info["primitive"] == "push" else "grasps"] += 1
            bars += bool(info["grasp_success"]) and info["grasped_shape"] == "bar"
            if terminated or truncated:
                break
        counts["plans"] += 1
        counts["plans with a bar grasped"] += bars > 0
        counts["bars grasped"] += bars
        counts["bars the plan grasped after its push"] += sum(p == "grasp" for p in primitives[first_push:])
    print(f"after the proof's first push, {actions} actions of the model: {dict(counts)}")


def shear_rule(model, env) -> None:
    push_after = getattr(model, "training_memory", None) or 2
    stats, rule_pushes = [], 0
    for path in slot_suite():
        actor = ShearRuleActor(model, env, push_after)
        stats += run_episodes(model, env, 3, 0, scene=read_scene_file(path), actor=actor)
        rule_pushes += actor.rule_pushes
    summary = {k: round(v, 3) for k, v in summarize(stats).items() if isinstance(v, float)}
    print(f"slot files, push rule among shear candidates after {push_after} refused grasps: {summary}; "
          f"{rule_pushes} pushes by the rule")


class LocalForgetMemory(FailureMemory):
    """``memory`` (the protocol's, its rules kept) whose scene change forgets only the masks within
    ``REACH`` of a moved pixel; ``resolution``: metres per heightmap pixel."""

    def __init__(self, memory: FailureMemory, resolution: float) -> None:
        super().__init__(memory.shape, resolution, memory.push_after, memory.push_candidates, memory.grasp_candidates)
        self.reach_pixels = round(REACH / resolution)

    def _observe(self, masked: np.ndarray, last_height: np.ndarray, last_action: int, height: np.ndarray,
                 refused: int) -> int:
        if last_action < 0:
            return 0
        moved = np.abs(height - last_height) > CHANGE_HEIGHT
        if np.count_nonzero(moved) <= self.change_pixels:
            return super()._observe(masked, last_height, last_action, height, refused)
        near = maximum_filter(moved, size=2 * self.reach_pixels + 1)  # a square of side 2 REACH
        masked[:, :, near] = False
        return 0


def local_forget(model, env) -> None:
    stats = []
    for path in slot_suite():
        actor = GreedyActor(model, env)
        actor.memory = LocalForgetMemory(actor.memory, env.unwrapped.world.grid.resolution)
        stats += run_episodes(model, env, 3, 0, scene=read_scene_file(path), actor=actor)
    summary = {k: round(v, 3) for k, v in summarize(stats).items() if isinstance(v, float)}
    print(f"slot files, the memory forgetting only within {REACH} m of a change: {summary}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["after-push", "shear-rule", "local-forget"])
    parser.add_argument("model")
    parser.add_argument("--actions", type=int, default=12, help="after-push: the model's actions a plan, at most")
    args = parser.parse_args()
    env_id, kwargs = env_settings(args.model, None, slot_suite()[0])
    env = make_env(env_id, kwargs)
    try:
        model = load_model(args.model, env)
        {"after-push": lambda: after_push(model, env, args.actions), "shear-rule": lambda: shear_rule(model, env),
         "local-forget": lambda: local_forget(model, env)}[args.what]()
    finally:
        env.close()


if __name__ == "__main__":
    main()
