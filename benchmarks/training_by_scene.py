"""What a run did in training, family by family: episodes, cleared, pushes (and how many its
reward paid), grasps and grasp success, from its ``monitor.csv`` (the ``scene`` column) and its
``actions.csv`` (one row an action).

``python benchmarks/training_by_scene.py RUN_DIR [RUN_DIR ...] [--from-step N]``: one Markdown
table a run; ``--from-step`` counts only the episodes that started at or after that step (the
late, mostly greedy part of a run). A run with one env only: the monitor's rows are its episodes
in order, as ``actions.csv`` numbers them.
"""

from __future__ import annotations

import argparse
import collections
import csv
import os


def monitor_rows(run_dir: str) -> list[dict[str, str]]:
    """The episodes of ``run_dir/monitor.csv`` in order (SB3's Monitor: one JSON line, then CSV)."""
    with open(os.path.join(run_dir, "monitor.csv"), newline="") as file:
        next(file)
        rows = list(csv.DictReader(file))
    if rows and "scene" not in rows[0]:
        raise ValueError(f"{run_dir}/monitor.csv has no scene column (a run from before issue 46)")
    return rows


def episode_actions(run_dir: str) -> dict[int, list[dict[str, str]]]:
    """``actions.csv``'s rows by episode number (env 0 only)."""
    by_episode: dict[int, list[dict[str, str]]] = collections.defaultdict(list)
    with open(os.path.join(run_dir, "actions.csv"), newline="") as file:
        for row in csv.DictReader(file):
            if row["env"] == "0":
                by_episode[int(row["episode"])].append(row)
    return by_episode


def tally(run_dir: str, from_step: int = 0) -> dict[str, collections.Counter]:
    """Per scene family: episodes, cleared, pushes, paid pushes, grasps, held grasps."""
    actions, counts = episode_actions(run_dir), collections.defaultdict(collections.Counter)
    for episode, row in enumerate(monitor_rows(run_dir)):
        taken = actions.get(episode, [])
        if not taken or int(taken[0]["step"]) < from_step:
            continue
        count = counts[row["scene"]]
        count["episodes"] += 1
        count["cleared"] += int(row["objects_grasped"]) == int(row["num_objects"])
        for action in taken:
            if action["primitive"] == "push":
                count["pushes"] += 1
                count["paid pushes"] += float(action["reward"]) > 0
            else:
                count["grasps"] += 1
                count["held"] += action["grasp_success"] == "True"
    return counts


def table(run_dir: str, from_step: int = 0) -> str:
    lines = [f"{run_dir} (episodes from step {from_step})", "",
             "| scene | episodes | cleared | pushes an episode | pushes paid | grasps | grasp success |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for scene, c in sorted(tally(run_dir, from_step).items()):
        success = f"{c['held'] / c['grasps']:.1%}" if c["grasps"] else "-"
        lines.append(f"| {scene} | {c['episodes']} | {c['cleared']} | {c['pushes'] / c['episodes']:.2f} | "
                     f"{c['paid pushes']} of {c['pushes']} | {c['grasps']} | {success} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--from-step", type=int, default=0)
    args = parser.parse_args()
    print("\n\n".join(table(run, args.from_step) for run in args.runs))


if __name__ == "__main__":
    main()
