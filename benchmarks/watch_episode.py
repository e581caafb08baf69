"""Watch a model play one scene file: each action from above, on the colour heightmap before it.

Plays ``SCENE`` (a scene file, for example a slot of ``sb3_pushgrasp/scenes/slot/``) with ``MODEL``
through the evaluation protocol (``GreedyActor``: greedy through the failure memory), at the model's
env id and profile, and writes one PNG: a panel per action (the next action in red: a push as an
arrow of the push distance, a grasp as its closing line with the two pads), titled with what it did
(held what, refused, a push's graspability gain and reward). This is how to see whether a policy
pushes where its grasps fail or grasps until the episode ends.

    .venv/bin/python benchmarks/watch_episode.py MODEL SCENE --out docs/watch.png [--max-actions 12]
        [--memory-grasps any|pads]
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sb3_pushgrasp.experiments.evaluate import env_settings, load_model
from sb3_pushgrasp.experiments.failure_memory import GreedyActor
from sb3_pushgrasp.experiments.figures import top_down_map
from sb3_pushgrasp.experiments.train import make_env
from sb3_pushgrasp.sim.scene_files import read_scene_file

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slot_scenes import _mark


def _outcome(info: dict, reward: float) -> str:
    if info["primitive"] == "push":
        gain = info.get("graspability_gain")
        return f"push: gain {gain:+.1%}, reward {reward:+.1f}" if gain is not None else f"push: reward {reward:+.1f}"
    return f"grasp: held {info['grasped_shape']}" if info["grasp_success"] else "grasp: nothing held"


def watch(model_path: str, scene: str, out: str, max_actions: int, columns: int = 4, grasps: str | None = None) -> None:
    env_id, kwargs = env_settings(model_path, None, scene, None)
    env = make_env(env_id, kwargs)
    model = load_model(model_path, env, "cpu")
    actor = GreedyActor(model, env, grasps=grasps)
    observation, _ = env.reset(seed=0, options={"scene": read_scene_file(scene)})
    actor.reset()
    base = env.unwrapped
    panels = []
    for _ in range(max_actions):  # bounded: the env truncates too
        before = base.heightmap.color.copy()
        action = actor(observation)
        observation, reward, terminated, truncated, info = env.step(action)
        panels.append((before, action, _outcome(info, float(reward))))
        if terminated or truncated:
            break
    rows = math.ceil(len(panels) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 4.4 * rows), squeeze=False)
    for k, axis in enumerate(axes.flat):
        if k >= len(panels):
            axis.axis("off")
            continue
        color, action, text = panels[k]
        top_down_map(axis, color, base.world.bounds, f"action {k + 1}: {text}")
        _mark(axis, base, action)
    name = os.path.basename(scene)
    figure.suptitle(f"{name}: {env_id}, {model_path}: "
                    f"{info['objects_grasped']} of {info['num_objects']} objects in {len(panels)} actions\n"
                    f"(greedy through the failure memory{', grasps where the pads have room' if actor.grasps == 'pads' else ''}; "
                    "each panel: the table before the action in red)", fontsize=11)
    figure.tight_layout(rect=(0, 0, 1, 0.95))
    figure.savefig(out, dpi=70)
    plt.close(figure)
    env.close()
    print(f"wrote {out}: {len(panels)} actions, {info['objects_grasped']} of {info['num_objects']} objects grasped")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model")
    parser.add_argument("scene")
    parser.add_argument("--out", required=True)
    parser.add_argument("--max-actions", type=int, default=12)
    parser.add_argument("--memory-grasps", choices=("any", "pads"), help="as evaluate's (default: the model's)")
    args = parser.parse_args()
    watch(args.model, args.scene, args.out, args.max_actions, grasps=args.memory_grasps)


if __name__ == "__main__":
    main()
