"""How often does a push gain graspability (issue 28's reward), for two ways of choosing pushes?

- ``on objects``: a random rotation at a random occupied pixel (the ``object`` exploration's push);
- ``beside objects``: the ``beside`` exploration's push (``exploration.push_beside``): a table pixel
  1.6-3.2 cm from the nearest object, pushing towards it;
- ``shear``: the ``shear`` exploration's push (``exploration.push_shear``, Danielczuk et al. 2018's
  boundary shear): an object touching another pushed along their boundary from beyond its edge, or
  the ``beside`` push where no object touches another.

``python benchmarks/push_gains.py [--scenario gathering] [--episodes 4] [--pushes 8]``, fast profile
(112 x 112, 16 rotations), ``PushGraspGain-v0``: per way, the pushes that gained (and were paid a
band) against those that did not (-0.1, no future value), and quantiles of the gain.
"""

from __future__ import annotations

import argparse
import collections

import gymnasium as gym
import numpy as np
import sb3_pushgrasp  # noqa: F401  (the env ids)
from sb3_pushgrasp.exploration import exploring_push, push_beside
from sb3_pushgrasp.vision.heightmap import OCCUPIED_HEIGHT


def on_objects(height: np.ndarray, color: np.ndarray, rng: np.random.Generator) -> tuple[int, int, int] | None:
    occupied = np.argwhere(height > OCCUPIED_HEIGHT)
    if not len(occupied):
        return None
    row, col = occupied[rng.integers(len(occupied))]
    return int(rng.integers(16)), int(row), int(col)


def beside_objects(height: np.ndarray, color: np.ndarray, rng: np.random.Generator) -> tuple[int, int, int] | None:
    """The ``beside`` exploration's push (``exploration.push_beside``, drawn from NumPy's global
    generator, seeded in :func:`main`)."""
    push = push_beside(height, 16)
    if push is None:
        return None
    rotation, pixel = push
    return rotation, *divmod(pixel, height.shape[-1])


def shear(height: np.ndarray, color: np.ndarray, rng: np.random.Generator) -> tuple[int, int, int] | None:
    """The ``shear`` exploration's push (``exploration.exploring_push``: ``push_shear``, else ``push_beside``)."""
    push = exploring_push(height, 16, "shear", color=color)
    if push is None:
        return None
    rotation, pixel = push
    return rotation, *divmod(pixel, height.shape[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="gathering")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--pushes", type=int, default=8, help="pushes per episode at most")
    parser.add_argument("--num-objects", type=int, default=6)
    parser.add_argument("--ways", nargs="+", default=["on objects", "beside objects", "shear"],
                        choices=["on objects", "beside objects", "shear"])
    args = parser.parse_args()
    env = gym.make("PushGraspGain-v0", heightmap_size=112, camera_image_size=(320, 240), num_rotations=16,
                   scenario=args.scenario, num_objects=args.num_objects)
    codec = env.unwrapped.codec
    ways = {"on objects": on_objects, "beside objects": beside_objects, "shear": shear}
    for name in args.ways:
        choose = ways[name]
        rng, counts, gains = np.random.default_rng(1), collections.Counter(), []
        np.random.seed(1)
        for episode in range(args.episodes):
            observation, _ = env.reset(seed=episode)
            for _ in range(args.pushes):
                chosen = choose(observation["height"][0], observation["color"], rng)
                if chosen is None:
                    break
                observation, reward, terminated, truncated, info = env.step(codec.encode("push", *chosen))
                counts["no gain" if info["no_future_value"] else "gained"] += 1
                counts[f"reward {reward:g}"] += 1
                gains.append(info["graspability_gain"])
                if terminated or truncated:
                    break
        quantiles = ", ".join(f"{q:.0%} {v:+.3f}" for q, v in zip((0.1, 0.5, 0.9), np.quantile(gains, [0.1, 0.5, 0.9]),
                                                                   strict=True))
        print(f"{args.scenario}, {name}: {counts['gained']} of {sum(counts[k] for k in ('gained', 'no gain'))} pushes "
              f"gained; rewards {dict(sorted((k, v) for k, v in counts.items() if k.startswith('reward')))}; "
              f"gain quantiles {quantiles}")
    env.close()


if __name__ == "__main__":
    main()
