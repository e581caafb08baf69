"""What grasping the simulator allows: scripted grasps that know every object's pose and shape.

Not a learner and not a speed benchmark: a reference point for the learned policies. Two planners:

- ``centre``: each action grasps the most isolated object not yet failed on (fewest failures
  first), at its largest part's centre across that part's narrow side (the L-block and tipped
  objects: their bounding box's centre across its narrow side; further tries of the same object
  take its other candidates).
- ``clear`` (default): the same grasp points, at whichever of the distinct rotations leaves both
  fingertips the most room in the height map (the finger pads' footprints beside the object must
  lie below the fingertips as they come down), over every object not yet failed on; a candidate
  that failed is not tried again.

Either way the grasp goes through the env's own discrete action (pixel, one of its rotations) and
physics, so it meets the same contact rules, 4 mm pixels and 22.5° steps as the network.

    .venv/bin/python benchmarks/scripted_grasps.py --env GraspOnly-v0 --episodes 10

prints per episode the actions, objects grasped and lost, and the running grasp success,
completion and action efficiency (docs/design.md §9); at the end, the failed grasps by cause (from the
primitive's own result) and target shape.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import gymnasium as gym
import numpy as np

import sb3_pushgrasp  # noqa: F401  (registers the env ids)
from sb3_pushgrasp.envs import push_grasp_env
from sb3_pushgrasp.callbacks.grasp_metrics import episode_scores
from sb3_pushgrasp.profiles import get_profile
from sb3_pushgrasp.sim.objects import ALL_SHAPES
from sb3_pushgrasp.sim.primitives import CLOSED_OPENING, GRASP_DEPTH, MIN_GRASP_Z, GraspResult

UPRIGHT = 0.7  # an object whose z axis has a smaller world-z component lies tipped
# The open Franka fingers' pads seen from above, metres from the point between the fingertips
# (measured from the finger links' boxes): along the closing direction, then across it.
PAD_ALONG, PAD_ACROSS = (0.036, 0.058), 0.012


def grasp_candidates(env, name: str) -> list[tuple[float, float, float]]:
    """``(x, y, angle)`` grasps of one object, best first: world metres, closing direction radians."""
    sim = env.world.sim
    position, quaternion = sim.pose(name)
    rotation = np.array(sim.client.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
    spec = ALL_SHAPES[env._shape_of(name)]
    low, high = sim.aabb(name)
    if rotation[2, 2] < UPRIGHT or spec.name == "l_block":
        extent = high - low
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
        across = (0.0 if extent[0] < extent[1] else math.pi / 2) if rotation[2, 2] < UPRIGHT else yaw + math.pi / 2
        centre = (float(low[0] + high[0]) / 2, float(low[1] + high[1]) / 2)
        return [(*centre, across), (*centre, across + math.pi / 2)]
    candidates = []
    for part in sorted(spec.parts, key=lambda p: -p.volume):
        centre = position + rotation @ np.asarray(part.offset)
        if part.kind == "box":
            axis = 0 if part.size[0] < part.size[1] else 1  # the fingers close along the narrow side
            angle = math.atan2(rotation[1, axis], rotation[0, axis])
        else:
            angle = math.atan2(rotation[1, 0], rotation[0, 0])
        candidates.append((float(centre[0]), float(centre[1]), angle))
    return candidates


def _height_at(env, points: np.ndarray) -> np.ndarray:
    """Height-map values (metres above the table) at world ``(N, 2)`` points; 0 outside the map."""
    grid, height = env.world.grid, env._heightmap.height
    rows, cols = grid.world_to_pixel(points[:, 0], points[:, 1])
    inside = (rows >= 0) & (rows < grid.size) & (cols >= 0) & (cols < grid.size)
    values = np.zeros(len(points))
    values[inside] = height[rows[inside], cols[inside]]
    return values


def finger_room(env, x: float, y: float, angle: float) -> float:
    """Metres between the descending fingertips and the highest surface under their pads (negative:
    a pad lands on something) for a grasp at world ``(x, y)`` closing along ``angle``."""
    along = np.array([math.cos(angle), math.sin(angle)])
    across = np.array([-along[1], along[0]])
    tip = max(float(_height_at(env, np.array([[x, y]]))[0]) - GRASP_DEPTH, MIN_GRASP_Z)
    steps = np.arange(PAD_ALONG[0], PAD_ALONG[1] + 1e-9, 0.002)
    offsets = np.arange(-PAD_ACROSS, PAD_ACROSS + 1e-9, 0.002)
    points = np.array([[x, y] + side * a * along + e * across for side in (-1, 1) for a in steps for e in offsets])
    return tip - float(_height_at(env, points).max())


def _flat_grasp(env, x: float, y: float, angle: float) -> int:
    grid, codec = env.world.grid, env.codec
    row, col = grid.world_to_pixel(x, y)
    rotations = codec.shape[1]
    rotation = round((angle % math.pi) / (2 * math.pi / rotations)) % rotations  # a grasp is symmetric
    last = grid.size - 1
    return codec.encode("grasp", rotation, int(np.clip(row, 0, last)), int(np.clip(col, 0, last)))


def clear_action(env, failures: dict[str, int], tried: set[tuple[str, int]]) -> tuple[int, str]:
    """The flat grasp with the most finger room over the objects fewest failed on (``tried``: the
    ``(object, action)`` pairs that failed), and that object's name."""
    rotations = env.codec.shape[1]
    distinct = [2 * math.pi * k / rotations for k in range(rotations // 2)]  # a grasp is symmetric
    fewest = min(failures.get(name, 0) for name in env.world.sim.object_names)
    best: tuple[float, int, str] | None = None
    for name in env.world.sim.object_names:
        if failures.get(name, 0) > fewest:
            continue
        for x, y, _ in grasp_candidates(env, name):
            for angle in distinct:
                action = _flat_grasp(env, x, y, angle)
                if (name, action) in tried:
                    continue
                room = finger_room(env, x, y, angle)
                if best is None or room > best[0]:
                    best = (room, action, name)
    if best is None:  # every candidate of the least-failed objects was tried: fall back to the centre planner
        return scripted_action(env, failures)
    return best[1], best[2]


def scripted_action(env, failures: dict[str, int]) -> tuple[int, str]:
    """The flat grasp action for the next object to try, and that object's name."""
    sim = env.world.sim
    names = sim.object_names
    xy = {name: sim.pose(name)[0][:2] for name in names}
    nearest = {k: min([float(np.linalg.norm(xy[k] - xy[o])) for o in names if o != k] or [1.0]) for k in names}
    target = min(names, key=lambda k: (failures.get(k, 0), -nearest[k]))
    options = grasp_candidates(env, target)
    x, y, angle = options[failures.get(target, 0) % len(options)]
    return _flat_grasp(env, x, y, angle), target


class GraspRecorder:
    """Keeps the last :class:`GraspResult` of the env's grasp primitive (the env reports only success)."""

    def __init__(self) -> None:
        self.last: GraspResult | None = None
        self._grasp = push_grasp_env.grasp
        push_grasp_env.grasp = self._record

    def _record(self, *args, **kwargs) -> GraspResult:
        self.last = self._grasp(*args, **kwargs)
        return self.last


def failure_cause(result: GraspResult | None) -> str:
    """Why a grasp failed, from its result: where the hand stopped and how far the fingers shut."""
    if result is None or not result.executed:
        return "not executed (out of reach)"
    blocked = "descent blocked" in result.reason
    shut = result.grip is not None and result.grip.opening < CLOSED_OPENING
    if blocked:
        return "descent blocked, fingers " + ("shut on nothing" if shut else "closed on something, not held")
    return "fingers shut on nothing" if shut else "closed on the object, not held after the lift"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="GraspOnly-v0")
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--profile", default="fast", choices=["fast", "paper"])
    parser.add_argument("--seed", type=int, default=2000, help="first scene seed (default: 2000)")
    parser.add_argument("--planner", default="clear", choices=["clear", "centre"], help="(default: clear)")
    args = parser.parse_args()
    recorder = GraspRecorder()
    env = gym.make(args.env, **get_profile(args.profile).env_kwargs)
    inner = env.unwrapped
    causes: Counter[tuple[str, str]] = Counter()
    successes = attempts = 0
    completions, efficiencies = [], []
    for episode in range(args.episodes):
        env.reset(seed=args.seed + episode)
        failures: dict[str, int] = {}
        tried: set[tuple[str, int]] = set()
        actions, done, info = 0, False, {}
        while not done:
            if args.planner == "clear":
                action, target = clear_action(inner, failures, tried)
            else:
                action, target = scripted_action(inner, failures)
            _, _, terminated, truncated, info = env.step(action)
            actions += 1
            attempts += 1
            successes += bool(info["grasp_success"])
            if info["objects_out_step"]:
                outcome = "held" if info["grasp_success"] else failure_cause(recorder.last)
                print(f"  action {actions}: {info['objects_out_step']} object(s) left the workspace; the grasp "
                      f"(target {target}): {outcome}")
            if not info["grasp_success"]:
                causes[failure_cause(recorder.last), inner._shape_of(target)] += 1
                failures[target] = failures.get(target, 0) + 1
                tried.add((target, action))
            done = terminated or truncated
        scores = episode_scores(info["num_objects"], info["objects_grasped"], actions)
        completions.append(scores["completion"])
        efficiencies.append(scores["action_efficiency"])
        print(f"episode {episode}: {actions} actions, grasped {info['objects_grasped']}/{info['num_objects']}, "
              f"lost {info['objects_out']} | grasp success {successes}/{attempts} = {successes / attempts:.1%}, "
              f"completion {np.mean(completions):.0%}, action efficiency {np.mean(efficiencies):.1%}", flush=True)
    env.close()
    print(f"failed grasps: {attempts - successes}")
    for (cause, shape), count in sorted(causes.items(), key=lambda item: -item[1]):
        print(f"  {count} x {cause} (target {shape})")


if __name__ == "__main__":
    main()
