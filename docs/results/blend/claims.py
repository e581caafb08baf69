"""Issue 29's calls: the paper's three claims and the project's method against the paper's rows, from
the collected run files of this folder; writes claims.md.

    .venv/bin/python docs/results/blend/claims.py [docs/results/blend]

Reads ``<env id>/seed_<s>/evaluation_<family>.json`` and ``actions.csv`` (as collect.py copies them).
For each comparison of :data:`~sb3_pushgrasp.experiments.stats.COMPARISONS`, on grasp success and on
completion, over the four evaluated families and over the challenging suite alone: the probability
of improvement [95 % CI] over the seeds both methods have, and its call
(:func:`~sb3_pushgrasp.experiments.stats.call_improvement`). Then the paper's speed claim: the first
training step at 80 % (and 60 %) rolling grasp success per method, IQM over seeds (a run that never
got there counts as its budget), and the chance that piecewise gets there first.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_pushgrasp.experiments.ablation import learning_speed
from sb3_pushgrasp.experiments.collected import evaluated_runs, run_seed, seed_folders
from sb3_pushgrasp.experiments.stats import (
    COMPARISONS,
    PAPER_COMPARISONS,
    PROJECT_COMPARISONS,
    call_improvement,
    format_interval,
    interval_estimates,
    probabilities_of_improvement,
)
from sb3_pushgrasp.experiments.sweep import run_budget

FAMILIES = ("challenging", "covering", "gathering", "random")  # the sweep's order: the same bootstrap draws
METRICS = ("grasp_success", "completion")
SPEED_PAIR = ("PushGrasp-v0", "PushGraspSingleReward-v0", "piecewise reaches it before single reward")


def scores(runs: dict[int, dict[str, dict]], metric: str, families: tuple[str, ...]) -> np.ndarray:
    """``(seeds, families)`` of one metric."""
    return np.array([[runs[seed][family][metric] for family in families] for seed in sorted(runs)])


def called(ours: dict[int, dict[str, dict]], theirs: dict[int, dict[str, dict]], metric: str,
           families: tuple[str, ...]) -> list[str]:
    """``[P [95 % CI], its call]`` that a run of ``ours`` beats one of ``theirs`` on ``metric``."""
    pair = {"ours": scores(ours, metric, families), "theirs": scores(theirs, metric, families)}
    estimate = probabilities_of_improvement(pair, pairs=(("ours", "theirs", "ours > theirs"),))["ours > theirs"]
    return [format_interval(estimate, percent=False), call_improvement(estimate, min(len(ours), len(theirs)))]


def comparison_lines(folder: Path) -> list[str]:
    lines = ["| comparison | scenes | seeds | grasp success: P [95 % CI] | call | completion: P [95 % CI] | call |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for better, other, label in COMPARISONS:
        ours, theirs = evaluated_runs(folder, better, FAMILIES), evaluated_runs(folder, other, FAMILIES)
        if not ours or not theirs:
            lines.append(f"| {label} | — | {len(ours)} / {len(theirs)} | not evaluated | — | not evaluated | — |")
            continue
        for scope, families in (("all four families", FAMILIES), ("challenging", ("challenging",))):
            cells = []
            for metric in METRICS:
                cells += called(ours, theirs, metric, families)
            lines.append(f"| {label} | {scope} | {len(ours)} / {len(theirs)} | " + " | ".join(cells) + " |")
    return lines


METHOD = PROJECT_COMPARISONS[0][0]  # the project's method
PAPER_METHODS = tuple(dict.fromkeys(name for pair in PAPER_COMPARISONS for name in pair[:2]))  # its Fig. 5 rows


def target_lines(folder: Path) -> list[str]:
    """Issue 29's target: the project's method ahead of every paper method on completion in the
    challenging suite, each probability of improvement's interval above 0.5."""
    lines = ["| the project's method against | seeds | challenging completion: P [95 % CI] | call |",
             "| --- | --- | --- | --- |"]
    ours, ahead = evaluated_runs(folder, METHOD, FAMILIES), []
    for other in PAPER_METHODS:
        theirs = evaluated_runs(folder, other, FAMILIES)
        if not ours or not theirs:
            lines.append(f"| {other} | {len(ours)} / {len(theirs)} | not evaluated | — |")
            ahead.append(False)
            continue
        interval, call = called(ours, theirs, "completion", ("challenging",))
        ahead.append(call == "holds")
        lines.append(f"| {other} | {len(ours)} / {len(theirs)} | {interval} | {call} |")
    verdict = "met" if all(ahead) else f"not met (called ahead of {sum(ahead)} of {len(ahead)})"
    return [*lines, "", f"Target, the method called ahead of every paper method there: **{verdict}**."]


def steps_to(folder: Path, env_id: str, threshold: float) -> dict[int, tuple[int | None, int]]:
    """``{seed: (first step at threshold or None, the run's budget)}`` from each collected run's
    actions.csv and run.json."""
    return {run_seed(run): (learning_speed(str(run), threshold=threshold)["steps_to_threshold"], run_budget(str(run)))
            for run in seed_folders(folder, env_id, holding="actions.csv")}


def speed_lines(folder: Path) -> list[str]:
    lines = ["| method | threshold | runs reaching it | first step (IQM [95 % CI]; budget where never) |",
             "| --- | --- | --- | --- |"]
    earlier = []
    for threshold in (0.8, 0.6):
        found = {env_id: steps_to(folder, env_id, threshold) for env_id in SPEED_PAIR[:2]}
        for env_id, crossings in found.items():
            if not crossings:
                lines.append(f"| {env_id} | {threshold:.0%} | no runs | — |")
                continue
            steps = np.array([budget if step is None else step for step, budget in crossings.values()], dtype=float)
            reached = sum(step is not None for step, _ in crossings.values())
            value, low, high = interval_estimates({env_id: steps})[env_id]
            lines.append(f"| {env_id} | {threshold:.0%} | {reached} of {len(steps)} | "
                         f"{value:.0f} [{low:.0f}, {high:.0f}] |")  # whole steps, as sweep.md writes them
        if all(found.values()):  # fewer steps is better: compare the actions left of the budget
            pair = {env_id: np.array([0 if step is None else budget - step for step, budget in c.values()], dtype=float)
                    for env_id, c in found.items()}
            estimate = probabilities_of_improvement(pair, pairs=(SPEED_PAIR,))[SPEED_PAIR[2]]
            runs = min(len(c) for c in found.values())
            earlier.append(f"| {SPEED_PAIR[2]} | {threshold:.0%} | {format_interval(estimate, percent=False)} | "
                           f"{call_improvement(estimate, runs)} |")
    if earlier:
        lines += ["", "| comparison | threshold | P [95 % CI] | call |", "| --- | --- | --- | --- |", *earlier]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default=str(Path(__file__).resolve().parent))
    folder = Path(parser.parse_args().folder)
    lines = ["# Issue 29's calls", "", "Made by `claims.py` from the run files of this folder. P is the probability "
             "that a run of the first method beats a run of the second on a scene family (ties half); a claim "
             "holds where the whole interval is above 0.5 with 3 runs or more of each method (design §9).", "",
             *comparison_lines(folder), "",
             "The paper's speed claim (rolling grasp success over 200 attempts during training):", "",
             *speed_lines(folder), "",
             "Issue 29's target, on completion in the challenging suite:", "", *target_lines(folder)]
    (folder / "claims.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
