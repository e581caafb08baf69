"""The blend grid's training figures and table (issues 28 and 29) from the files collected next to
this script (``<env id>/seed_<s>/actions.csv``, as collect.py copies them), so a fresh checkout can
redraw them: from the repository root, ``.venv/bin/python docs/results/blend/figures.py``.

Writes ``training.md`` here (per run: grasp success, push share, tables cleared over its last 1000
actions, and the step and minute at 70 % rolling success) and ``docs/blend_training.png`` (rolling
grasp success, mean over seeds with a 95 % bootstrap band per method) and
``docs/blend_actions.png`` (what each method did, per block of 500 actions). Training-time
figures only: no evaluation seeds.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from sb3_pushgrasp.experiments.collected import seed_folders
from sb3_pushgrasp.experiments.actions_table import format_run_summaries, plot_action_blocks
from sb3_pushgrasp.experiments.plot import plot_runs

HERE = Path(__file__).resolve().parent
DOCS = HERE.parents[1]
REPOSITORY = HERE.parents[2]
METHODS = {  # env id: label in the figures
    "PushGraspGain-v0": "project's method (PushGraspGain-v0)",
    "PushGrasp-v0": "paper: dual view, push + grasp, piecewise",
    "PushGraspSingleView-v0": "paper: single view",
    "PushGraspSingleReward-v0": "paper: single reward",
    "GraspOnly-v0": "paper: grasp only",
}


def run_folders(root: Path) -> list[tuple[str, Path]]:
    """``(env id, folder)`` of every collected run under ``root``, by method then seed."""
    found = []
    for env_id in METHODS:
        found += [(env_id, folder) for folder in seed_folders(root, env_id, holding="actions.csv")]
    return found


def main(root: Path) -> None:
    runs = run_folders(root)
    if not runs:
        raise SystemExit(f"no collected runs under {root} (expected <env id>/seed_<s>/actions.csv)")
    os.chdir(REPOSITORY)  # the tables name the runs by their paths in the repository
    folders = [os.path.relpath(folder.resolve(), REPOSITORY) for _, folder in runs]
    labels = [METHODS[env_id] for env_id, _ in runs]
    (HERE / "training.md").write_text(format_run_summaries(folders, last=1000) + "\n", encoding="utf-8")
    plot_runs(folders, str(DOCS / "blend_training.png"), labels=labels,
              title="Trained on the blend (random 3 : packed 1): rolling grasp success")
    plot_action_blocks(folders, str(DOCS / "blend_actions.png"), 500, labels=labels)
    print("\n".join(folders))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
