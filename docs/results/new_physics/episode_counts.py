"""What the greedy models did per evaluation episode: grasps, pushes and objects lost, over seeds.

    .venv/bin/python docs/results/new_physics/episode_counts.py [docs/results/new_physics]

Reads every ``<env id>/seed_<s>/evaluation_<family>.json`` under the folder (the copies that
``collect.py`` makes) and prints one Markdown row per method and family: the seeds found, then the
mean over all their episodes of grasps, pushes and objects that left the workspace per episode,
and the share of episodes that cleared the table.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from sb3_pushgrasp.experiments.collected import evaluations

METHODS = ("PushGrasp-v0", "PushGraspSingleView-v0", "PushGraspSingleReward-v0", "GraspOnly-v0")
FAMILIES = ("random", "covering", "gathering", "challenging")


def episodes_of(folder: str, method: str, family: str) -> tuple[list[int], list[dict]]:
    """The seeds with an evaluation of ``family`` and all their per-episode records."""
    found = evaluations(folder, method, family)  # by the run folder's seed, whatever --seed the evaluation had
    return sorted(found), [episode for seed in sorted(found) for episode in found[seed]["per_episode"]]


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
