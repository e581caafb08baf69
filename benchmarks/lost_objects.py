"""How often does a grasp lose an object off the table, and when in the grasp does it start to fly?

Not a speed benchmark: a fidelity check of the hand. Random grasps (a random rotation at a random
occupied pixel, the ``object`` exploration's grasp) on ``PushGraspGain-v0`` at the fast profile
(112 x 112, 16 rotations), random 10-object scenes. A real Franka Hand closes at most at 5 cm/s a
finger; an object it fails to hold drops or tips, it is not thrown out of a 45 cm workspace.

``python benchmarks/lost_objects.py [--seeds 1 2 3 4] [--episodes 6]`` prints per seed the grasps,
those held and the objects lost by failed grasps, then for each lost object the physics step of
the grasp at which it first moved faster than 0.5 m/s, the finger opening then and over the four
steps before (metres between the pads), and the tool's height.
"""

from __future__ import annotations

import argparse
import itertools

import gymnasium as gym
import numpy as np

import sb3_pushgrasp  # noqa: F401  (the env ids)
from sb3_pushgrasp.vision.heightmap import OCCUPIED_HEIGHT

FAST = 0.5  # m/s: an object moving faster than this has been thrown


def random_grasp(env: gym.Env, height: np.ndarray, rng: np.random.Generator) -> int | None:
    """A flat grasp action at a random occupied pixel and rotation, or None on an empty table."""
    codec = env.unwrapped.codec
    occupied = np.argwhere(height > OCCUPIED_HEIGHT)
    if not len(occupied):
        return None
    row, col = occupied[rng.integers(len(occupied))]
    rotation = int(rng.integers(codec.num_rotations))
    return int(codec.join(codec.primitive_index("grasp"), rotation, int(row) * codec.width + int(col)))


def thrown_at(frames: list[tuple[dict[str, np.ndarray], float, float]], name: str) -> str:
    """When ``name`` first moved faster than :data:`FAST` in the recorded physics steps."""
    track = [(k, poses[name]) for k, (poses, _, _) in enumerate(frames) if name in poses]
    for (_, before), (k, after) in itertools.pairwise(track):
        speed = float(np.linalg.norm(after - before)) * 240.0
        if speed > FAST:
            openings = [round(frames[j][1] * 1000, 1) for j in range(max(0, k - 4), k + 1)]
            return (f"{name}: {speed:.2f} m/s at physics step {k} of {len(frames)}, finger opening (mm) {openings}, "
                    f"tool at {frames[k][2] * 100:.1f} cm")
    return f"{name}: never faster than {FAST} m/s (pushed or rolled out)"


def _frame(world) -> tuple[dict[str, np.ndarray], float, float]:
    """Every object's position, the finger opening and the tool's height, now."""
    poses = {name: world.sim.pose(name)[0].copy() for name in world.object_names}
    return poses, world.robot.finger_opening(), float(world.robot.tool_pose()[0][2])


def run_seed(seed: int, episodes: int) -> tuple[int, int, list[str]]:
    env = gym.make("PushGraspGain-v0", heightmap_size=112, camera_image_size=(320, 240), num_rotations=16)
    world = env.unwrapped.world
    rng = np.random.default_rng(seed)
    grasps, held, lost = 0, 0, []
    for episode in range(episodes):
        observation, _ = env.reset(seed=seed * 1000 + episode)
        for _ in range(30):  # bounded: at most 30 grasps an episode
            action = random_grasp(env, observation["height"][0], rng)
            if action is None:
                break
            frames: list[tuple[dict[str, np.ndarray], float, float]] = []
            names_before = list(world.object_names)
            with world.watching(lambda frames=frames: frames.append(_frame(world)), 1):
                observation, _, terminated, truncated, info = env.step(action)
            grasps, held = grasps + 1, held + bool(info["grasp_success"])
            if info["objects_out_step"] and not info["grasp_success"]:
                lost += [thrown_at(frames, name) for name in names_before if name not in world.object_names]
            if terminated or truncated:
                break
    env.close()
    return grasps, held, lost


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--episodes", type=int, default=6, help="episodes per seed (default: 6)")
    args = parser.parse_args()
    totals = np.zeros(3, dtype=int)
    for seed in args.seeds:
        grasps, held, lost = run_seed(seed, args.episodes)
        totals += (grasps, held, len(lost))
        print(f"seed {seed}: {grasps} grasps, {held} held, {len(lost)} objects lost by failed grasps", flush=True)
        for line in lost:
            print("   ", line)
    grasps, held, lost = totals
    print(f"all: {grasps} grasps, {held} held ({held / max(grasps, 1):.1%}), {lost} objects lost by failed grasps "
          f"({lost / max(grasps, 1):.1%} of grasps)")


if __name__ == "__main__":
    main()
