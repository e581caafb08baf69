"""Frames from the side of a failed grasp whose pads slip off, without and with the finger speed cap.

Not a speed benchmark: a picture to look at whenever the hand's grip changes. Random grasps (as
``lost_objects.py``) on ``PushGraspGain-v0`` at the fast profile are played, with the hand as it was
before the cap (no sub-steps, bare force only), until a failed grasp throws an object out of the
workspace; that grasp is then replayed from the same state with the hand as it is now. Each row
looks at the grasp's target across the hand's closing axis (the fingers close left-right): 8
frames 2 physics steps apart around the step at which the object flew fastest without the cap
(the same steps in both rows), each with the opening between the pads and the fastest object's
speed.

    .venv/bin/python benchmarks/slip_frames.py [--seed 1] [--out docs/slip_frames.png]
"""

from __future__ import annotations

import argparse
import math
from contextlib import contextmanager

import gymnasium as gym
import numpy as np
from frames import save_frame_rows
from lost_objects import random_grasp

import sb3_pushgrasp.sim.fingers as fingers
import sb3_pushgrasp.sim.panda as panda
from sb3_pushgrasp.sim.cameras import CameraConfig, capture

FRAMES = 8
MAKE = {"id": "PushGraspGain-v0", "heightmap_size": 112, "camera_image_size": (320, 240), "num_rotations": 16}


@contextmanager
def hand_before_the_cap():
    """The hand as before the finger speed cap: one PyBullet step a physics step, no brake."""
    saved = panda.GRIP_SUBSTEPS, fingers.FINGER_CAP_SPEED
    panda.GRIP_SUBSTEPS, fingers.FINGER_CAP_SPEED = 1, math.inf
    try:
        yield
    finally:
        panda.GRIP_SUBSTEPS, fingers.FINGER_CAP_SPEED = saved


def find_throw(seed: int, max_episodes: int = 12) -> tuple[int, list[int]] | None:
    """(episode seed, actions up to and including the first grasp that throws an object) with the
    hand before the cap, or None within ``max_episodes``."""
    rng = np.random.default_rng(seed)
    with hand_before_the_cap():
        env = gym.make(**MAKE)
        try:
            for episode in range(max_episodes):
                observation, _ = env.reset(seed=seed * 1000 + episode)
                actions: list[int] = []
                for _ in range(30):  # bounded: at most 30 grasps an episode
                    action = random_grasp(env, observation["height"][0], rng)
                    if action is None:
                        break
                    actions.append(action)
                    observation, _, terminated, truncated, info = env.step(action)
                    if info["objects_out_step"] and not info["grasp_success"]:
                        return seed * 1000 + episode, actions
                    if terminated or truncated:
                        break
        finally:
            env.close()
    return None


def replay(episode_seed: int, actions: list[int], capped: bool) -> tuple[list[tuple[np.ndarray, float, str]], str]:
    """Replay ``actions`` with the hand before the cap, the last one with the hand ``capped`` or
    not, filming that last grasp; its frames ``(image, fastest object's speed m/s, label)`` and its outcome."""
    env = gym.make(**MAKE)
    world, codec = env.unwrapped.world, env.unwrapped.codec
    frames: list[tuple[np.ndarray, float, str]] = []
    _, rotation, pixel = codec.split(actions[-1])
    angle = 2 * math.pi * rotation / codec.num_rotations
    x, y = (float(v) for v in world.grid.pixel_to_world(pixel // codec.width, pixel % codec.width))
    side = np.array([-math.sin(angle), math.cos(angle), 0.0])  # looking across the closing axis
    target = np.array([x, y, 0.05])
    camera = CameraConfig(position=tuple(target - 0.4 * side + [0.0, 0.0, 0.03]), target=tuple(target),
                          fov_deg=30.0, image_size=(320, 240), name="side")
    previous: dict[str, np.ndarray] = {}

    def film() -> None:
        poses = {name: world.sim.pose(name)[0] for name in world.object_names}
        speed = max((np.linalg.norm(poses[n] - previous[n]) * 120.0 for n in poses if n in previous), default=0.0)
        previous.clear()
        previous.update(poses)
        label = f"opening {world.robot.finger_opening() * 1e3:.1f} mm\nfastest object {speed:.2f} m/s"
        frames.append((capture(world.sim, camera).rgb, speed, label))

    try:
        with hand_before_the_cap():
            env.reset(seed=episode_seed)
            for action in actions[:-1]:
                env.step(action)
        if capped:
            outcome = _filmed_step(env, actions[-1], film)
        else:
            with hand_before_the_cap():
                outcome = _filmed_step(env, actions[-1], film)
    finally:
        env.close()
    return frames, outcome


def _filmed_step(env: gym.Env, action: int, film) -> str:
    world = env.unwrapped.world
    with world.watching(film, 2):
        _, _, _, _, info = env.step(action)
    return (f"grasp {'held' if info['grasp_success'] else 'failed'}, "
            f"{info['objects_out_step']} object(s) out of the workspace")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="docs/slip_frames.png")
    args = parser.parse_args()
    found = find_throw(args.seed)
    if found is None:
        raise SystemExit(f"no grasp threw an object within the first episodes of seed {args.seed}; try another --seed")
    episode_seed, actions = found
    rows, throw = [], None
    for capped, name in ((False, "before the speed cap"), (True, "with the speed cap")):
        frames, outcome = replay(episode_seed, actions, capped)
        print(f"{name}: {outcome} ({len(frames)} frames)")
        if throw is None:  # the frame at which an object flew fastest, without the cap; both rows show the same steps
            throw = int(np.argmax([speed for _, speed, _ in frames]))
        picks = np.clip(np.arange(throw - 5, throw - 5 + FRAMES), 0, len(frames) - 1)
        rows.append((f"{name}: {outcome}", [(frames[k][0], f"step {2 * k + 2}\n{frames[k][2]}") for k in picks]))
    save_frame_rows(rows, args.out, f"The same failed grasp (episode seed {episode_seed}, grasp {len(actions)}) from the side, "
                    "fingers closing left-right, 2 physics steps = 1/120 s apart", (2.8, 3.0))


if __name__ == "__main__":
    main()
