"""The pilot's tables and figures from its run folders (issue 28): run from the repository root,
``.venv/bin/python docs/results/pilot_gain/figures.py [RUNS]`` (default ``runs/pilot_gain``). Writes
``summary.md``, ``blocks.md`` and ``validation.md`` (the aids' packed validation, from each run's
``validation_packed*.json``, written by ``validate.sh``) next to this script, and
``docs/pilot_gain_training.png`` and ``docs/pilot_gain_actions.png``. Every figure is a
training-time figure: no evaluation seeds."""

from __future__ import annotations

import glob
import json
import os
import sys
from collections.abc import Sequence

from sb3_pushgrasp.experiments.actions_table import (action_blocks, episode_ends, format_action_blocks,
                                                     format_run_summaries, plot_action_blocks)
from sb3_pushgrasp.experiments.plot import plot_runs, read_actions

HERE = os.path.dirname(os.path.abspath(__file__))
DESIGNS = {"A": "A: exploration object", "B": "B: C + grasp symmetry", "C": "C: exploration beside",
           "D": "D: C + surprise replay", "E": "E: C + grasp first 500",
           "F": "F: C + packed scenes (random:3,packed:1)"}


def _read(path: str) -> dict:
    with open(path, encoding="utf-8") as handle:
        return json.load(handle)


def _margins(found: dict, control_path: str) -> str:
    """Completion and grasp success minus the control's on the same scenes and CPU, in points."""
    if not os.path.isfile(control_path):
        return "— | —"
    control = _read(control_path)
    return " | ".join(f"{100 * (found[key] - control[key]):+.1f}" for key in ("completion", "grasp_success"))


def validation_table(folders: Sequence[str], last: int = 1000, name: str = "validation_packed.json",
                     control: str | None = None) -> str:
    """A Markdown table, one row per validation file matching ``name`` (a glob) in a run folder: grasp success
    and tables cleared over its last ``last`` training actions, then the validation's completion,
    grasp success, action efficiency and pushes per episode (greedy, through the failure memory).
    With ``control`` (a run folder), two more columns: completion and grasp success minus the
    control's file of the same name (the same scenes on the same CPU), in points."""
    header = (f"| run | training grasp success (last {last}) | tables cleared in training | validation: episodes | "
              "completion | grasp success | action efficiency | pushes per episode |"
              + (" completion vs control (points) | grasp success vs control (points) |" if control else ""))
    lines = [header, "|" + " --- |" * (header.count("|") - 1)]
    files = [(folder, os.path.join(folder, match)) for folder in folders for match in sorted(glob.glob(name, root_dir=folder))]
    for folder, path in files:
        found = _read(path)
        training = action_blocks(read_actions(folder)[-last:], last, episode_ends(folder) or [])[0]
        cleared = "—" if training["cleared"] is None else f"{training['cleared']:.0%}"
        lines.append(f"| {path} | {training['grasp_success']:.0%} | {cleared} | {found['episodes']} | "
                     f"{found['completion']:.0%} | {found['grasp_success']:.1%} | {found['action_efficiency']:.1%} | "
                     f"{found['pushes_per_episode']:.2f} |"
                     + (f" {_margins(found, os.path.join(control, os.path.basename(path)))} |" if control else ""))
    return "\n".join(lines)


def main(runs: str) -> None:
    found = [(design, seed) for design in DESIGNS for seed in range(5)
             if os.path.isfile(os.path.join(runs, design, f"seed_{seed}", "actions.csv"))]
    folders = [os.path.join(runs, design, f"seed_{seed}") for design, seed in found]
    labels = [DESIGNS[design] for design, _ in found]
    with open(os.path.join(HERE, "summary.md"), "w", encoding="utf-8") as handle:
        handle.write(format_run_summaries(folders, last=1000) + "\n")
    with open(os.path.join(HERE, "blocks.md"), "w", encoding="utf-8") as handle:
        handle.write("\n\n".join(format_action_blocks(folder, 500) for folder in folders) + "\n")
    with open(os.path.join(HERE, "validation.md"), "w", encoding="utf-8") as handle:
        handle.write("20 packed scenes (seeds 1,500,000-1,500,019), each run on the machine that trained it:\n\n"
                     + validation_table(folders) + "\n\n60 packed scenes (seeds 1,500,000-1,500,059), compared only "
                     "on one CPU (the file's suffix; C/seed_1 is the control, the shipped model in fp32; a run's "
                     "margins are against the control's file of the same CPU):\n\n"
                     + validation_table(folders, name="validation_packed_60_*.json", control=os.path.join(runs, "C", "seed_1"))
                     + "\n")
    docs = os.path.dirname(os.path.dirname(HERE))
    plot_runs(folders, os.path.join(docs, "pilot_gain_training.png"), labels=labels,
              title="Pilot of PushGraspGain-v0: rolling grasp success")
    plot_action_blocks(folders, os.path.join(docs, "pilot_gain_actions.png"), 500, labels=labels)
    print("\n".join(folders))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "runs/pilot_gain")
