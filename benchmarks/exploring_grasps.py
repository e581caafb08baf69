"""How often does an exploring grasp hold, by exploration rule: ``"object"`` (a random rotation at a
random occupied pixel) against ``"access"`` (a random pair where the open pads land on free space,
``exploration.grasp_access``), on the scenes a learner meets.

For each family and episode the scene is drawn (``reset(seed=episode)``); on slot scenes one
boundary-shear push is made first (``exploration.exploring_push``, rule ``"shear"``: a bar grasp is then possible in about
a third of the scenes, ``benchmarks/push_access.py``), so that the count says whether exploring grasps
find the bars a push has freed. Each rule's ``--grasps`` grasps are made from that world restored
(``PushGraspEnv.save_state``); a line per family and rule: grasps that held, of those made.

``python benchmarks/exploring_grasps.py [--families random packed slot] [--episodes 6] [--grasps 8]``,
the fast profile's env (112 x 112, 16 rotations); about 2 minutes on one core.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import sb3_pushgrasp  # noqa: F401  (the env ids)
from sb3_pushgrasp.exploration import explore_at_objects, exploring_push

RULES = ("object", "access")


def drawn_scene(env, family: str, episode: int) -> dict:
    """The observation of ``family``'s scene ``episode`` as drawn; on slot scenes after one shear push
    (the same push each time the scene is drawn: drawn with the episode as its seed)."""
    observation, _ = env.reset(seed=episode)
    if family == "slot":
        draws = np.random.get_state()
        np.random.seed(episode)
        rotation, pixel = exploring_push(observation["height"][0], 16, "shear", env.heightmap_resolution,
                                         observation["color"])
        np.random.set_state(draws)
        observation = env.step(env.codec.encode("push", rotation, *divmod(pixel, 112)))[0]
    return observation


def grasps_held(env, family: str, episode: int, rule: str, grasps: int) -> int:
    """How many of ``grasps`` exploring grasps by ``rule`` hold, each from the drawn scene: restored
    (``save_state``), or drawn again after a grasp that held (a body left: no restoring then)."""
    grasp, held = env.codec.primitives.index("grasp"), 0
    observation = drawn_scene(env, family, episode)
    state = env.save_state()
    for _ in range(grasps):
        env.restore_state(state)
        action = explore_at_objects(observation["height"][0], env.codec, lambda: grasp, rule,
                                    env.heightmap_resolution, observation["color"])
        if env.step(action)[4]["grasp_success"]:
            held += 1
            env.discard_state(state)
            observation = drawn_scene(env, family, episode)
            state = env.save_state()
    env.discard_state(state)
    return held


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", nargs="+", default=["random", "packed", "slot"])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--grasps", type=int, default=8, help="grasps a rule makes from each scene")
    args = parser.parse_args()
    for family in args.families:
        env = gym.make("PushGrasp-v0", heightmap_size=112, camera_image_size=(320, 240), num_rotations=16,
                       scenario=family).unwrapped
        held, start = dict.fromkeys(RULES, 0), time.perf_counter()
        np.random.seed(0)
        for episode in range(args.episodes):
            for rule in RULES:
                held[rule] += grasps_held(env, family, episode, rule, args.grasps)
        made = args.episodes * args.grasps
        print(f"{family}{' after one shear push' if family == 'slot' else ''}: "
              + ", ".join(f"{rule} {held[rule]} of {made} held" for rule in RULES)
              + f" ({time.perf_counter() - start:.0f} s)")
        env.close()


if __name__ == "__main__":
    main()
