"""What the greedy models did per evaluation episode: grasps, pushes and objects lost, over seeds.

    .venv/bin/python docs/results/new_physics/episode_counts.py [docs/results/new_physics]

Reads every ``<env id>/seed_<s>/evaluation_<family>.json`` under the folder (the copies that
``collect.py`` makes) and prints one Markdown row per method and family: the seeds found, then the
mean over all their episodes of grasps, pushes and objects that left the workspace per episode,
and the share of episodes that cleared the table.
"""

from __future__ import annotations

import glob
import json
import os
import sys
from pathlib import Path

import numpy as np

METHODS = ("PushGrasp-v0", "PushGraspSingleView-v0", "PushGraspSingleReward-v0", "GraspOnly-v0")
FAMILIES = ("random", "covering", "gathering", "challenging")


def episodes_of(folder: str, method: str, family: str) -> tuple[list[int], list[dict]]:
    """The seeds with an evaluation of ``family`` and all their per-episode records."""
    seeds, episodes = [], []
    pattern = os.path.join(folder, method, "seed_*", f"evaluation_{family}.json")
    for path in sorted(glob.glob(pattern)):
        run_folder = os.path.basename(os.path.dirname(path))  # seed_<s>: the training seed, whatever --seed the evaluation had
        seeds.append(int(run_folder.removeprefix("seed_")))
        episodes.extend(json.loads(Path(path).read_text(encoding="utf-8"))["per_episode"])
    return seeds, episodes


def count_row(method: str, family: str, seeds: list[int], episodes: list[dict]) -> str:
    """One Markdown table row; means are per episode over every seed's episodes."""
    grasps = np.mean([e["grasps"] for e in episodes])
    pushes = np.mean([e["pushes"] for e in episodes])
    lost = np.mean([e["objects_out"] for e in episodes])
    cleared = np.mean([e["objects_grasped"] == e["num_objects"] for e in episodes])
    seed_list = " ".join(map(str, sorted(seeds)))
    return (f"| `{method}` | {family} | {seed_list} | {len(episodes)} | {grasps:.1f} | {pushes:.1f} | {lost:.1f} "
            f"| {100 * cleared:.1f} % |")


def main(folder: str) -> None:
    print("| method | family | seeds | episodes | grasps | pushes | objects lost | cleared |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for method in METHODS:
        for family in FAMILIES:
            seeds, episodes = episodes_of(folder, method, family)
            if episodes:
                print(count_row(method, family, seeds, episodes))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__)))
