"""Does a cheaper learning rule learn as well? Issue 48's test: the runs of one env id in two results
folders (a changed rule and the exact one, each laid out as the sweep leaves it), compared family
by family and on final rolling training success: the changed rule's IQM over its seeds against the
exact rule's IQM and 95 % interval (inside, above or below it), and the probability that a run of
the one beats a run of the other.

    .venv/bin/python benchmarks/learning_parity.py docs/results/acted docs/results/blend
"""

from __future__ import annotations

import argparse

import numpy as np

from sb3_pushgrasp.experiments.ablation import learning_speed
from sb3_pushgrasp.experiments.collected import evaluated_runs, seed_folders
from sb3_pushgrasp.experiments.stats import (call_improvement, format_interval, interval_estimates,
                                             probabilities_of_improvement)

FAMILIES = ("random", "covering", "gathering", "challenging")
METRICS = ("grasp_success", "completion", "action_efficiency")


def family_scores(folder: str, env_id: str, families: tuple[str, ...]) -> dict[str, np.ndarray]:
    """``{metric: (seeds, families)}`` of every run evaluated on all ``families``."""
    runs = evaluated_runs(folder, env_id, families)
    if not runs:
        raise SystemExit(f"no run of {env_id} in {folder} is evaluated on all of {', '.join(families)}")
    return {metric: np.array([[runs[seed][f][metric] for f in families] for seed in sorted(runs)]) for metric in METRICS}


def final_rolling(folder: str, env_id: str) -> np.ndarray:
    """Each trained run's rolling grasp success over its last 200 grasps, ``(seeds,)``."""
    runs = seed_folders(folder, env_id, holding="actions.csv")
    return np.array([learning_speed(str(run))["final_rolling_success"] for run in runs])


def row(label: str, new: np.ndarray, ref: np.ndarray) -> str:
    """A Markdown row: the new rule's IQM [CI], the reference's, and where the one lies against the
    other's interval: inside, above or below (by how many points)."""
    estimates = interval_estimates({"new": new, "ref": ref})
    value, low, high = estimates["new"][0], estimates["ref"][1], estimates["ref"][2]
    where = "inside" if low <= value <= high else \
        f"above by {100 * (value - high):.1f} points" if value > high else f"below by {100 * (low - value):.1f} points"
    return f"| {label} | {format_interval(estimates['new'])} | {format_interval(estimates['ref'])} | {where} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("new", help="results folder of the changed rule")
    parser.add_argument("reference", help="results folder of the exact rule")
    parser.add_argument("--env", default="PushGraspGain-v0")
    parser.add_argument("--families", nargs="+", default=list(FAMILIES))
    args = parser.parse_args()
    families = tuple(args.families)
    new, ref = family_scores(args.new, args.env, families), family_scores(args.reference, args.env, families)
    print(f"{args.env}: {len(new['grasp_success'])} seeds in {args.new} against {len(ref['grasp_success'])} in "
          f"{args.reference}\n")
    print("| measure | new rule: IQM [95 % CI] | exact rule | new IQM against the exact interval |")
    print("| --- | --- | --- | --- |")
    print(row("final rolling training success", final_rolling(args.new, args.env), final_rolling(args.reference, args.env)))
    for metric in METRICS:
        for column, family in enumerate(families):
            print(row(f"{family}: {metric.replace('_', ' ')}", new[metric][:, column], ref[metric][:, column]))
    print("\n| pooled over the families | P(new run > exact run) [95 % CI] | call |\n| --- | --- | --- |")
    runs = min(len(new["grasp_success"]), len(ref["grasp_success"]))
    for metric in ("grasp_success", "completion"):
        pairs = (("new", "ref", metric),)
        estimate = probabilities_of_improvement({"new": new[metric], "ref": ref[metric]}, pairs)[metric]
        print(f"| {metric.replace('_', ' ')} | {format_interval(estimate, percent=False)} | "
              f"{call_improvement(estimate, runs)} |")


if __name__ == "__main__":
    main()
