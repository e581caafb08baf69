"""A user's own loop against the evaluation protocol (issue 46): ``model.predict(obs, state,
episode_start, deterministic=True)`` with the state passed back carries the failure memory, so it
should play as ``evaluate`` does; without the state it is the bare argmax, which repeats a grasp
that changed nothing until the env truncates the episode.

Plays a scene family (default the challenging suite, 5 episodes a file, the evaluation's seeds
and jitter) with the shipped model (or ``--model``) through ``--loop``: ``state`` (the state passed
back) or ``plain`` (``model.predict(obs, deterministic=True)``), and prints the summary beside
nothing else; compare it with ``sb3-pushgrasp evaluate --scenario challenging --episodes 5 --seed 2``.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/predict_loop.py --loop state
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from sb3_pushgrasp.experiments.evaluate import env_settings, format_table, load_model, run_episodes, summarize
from sb3_pushgrasp.experiments.shipped import shipped_model
from sb3_pushgrasp.experiments.train import make_env
from sb3_pushgrasp.sim.scene_families import scene_family
from sb3_pushgrasp.sim.scene_files import read_scene_file


class PredictLoop:
    """``actor(obs)`` as a user's script acts: ``model.predict``, with or without the state passed back."""

    def __init__(self, model, with_state: bool) -> None:
        self.model, self.with_state = model, with_state
        self.state, self.start = None, True

    def reset(self) -> None:
        self.start = True

    def __call__(self, observation) -> int:
        if not self.with_state:
            return int(self.model.predict(observation, deterministic=True)[0])
        action, self.state = self.model.predict(observation, state=self.state, episode_start=np.array([self.start]),
                                                deterministic=True)
        self.start = False
        return int(action)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loop", choices=("state", "plain"), default="state")
    parser.add_argument("--model", default=None)
    parser.add_argument("--scenario", default="challenging")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--output", help="JSON of the summary")
    args = parser.parse_args()
    model_path = args.model or shipped_model()
    files = scene_family(args.scenario).files()
    env_id, kwargs = env_settings(model_path, None, files[0] if files else args.scenario)
    env = make_env(env_id, kwargs)
    model = load_model(model_path, env)
    actor = PredictLoop(model, args.loop == "state")
    stats = []
    for path in files or [None]:
        scene = read_scene_file(path) if path else None
        stats += run_episodes(model, env, args.episodes, args.seed, scene=scene, actor=actor)
    env.close()
    summary = {"loop": args.loop, "scenario": args.scenario, "seed": args.seed, **summarize(stats)}
    print(f"model.predict loop ({args.loop}) on {args.scenario}, {args.episodes} episodes a scene, seed {args.seed}:")
    print(format_table(summary))
    if args.output:
        with open(args.output, "w", encoding="utf-8") as handle:
            json.dump(summary, handle, indent=2)


if __name__ == "__main__":
    main()
