"""Issue 28's targets held against the collected evaluations of this folder; writes targets.md.

    .venv/bin/python docs/results/franka_hand/targets.py [docs/results/franka_hand] [--shipped SEED]

Reads ``<env id>/seed_<s>/evaluation_<family>.json`` (as collect.py copies them): for the project's
method, IQM [95 % CI] over seeds on the random and challenging families against the targets, the
challenging completion against grasp only's (IQM difference), the lone cube per seed (grasped
within 2 actions in every episode), with ``--shipped`` the same numbers for that one seed, then a
row per seed and family.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_pushgrasp.experiments.collected import evaluations
from sb3_pushgrasp.experiments.stats import format_interval, interval_estimates

METHOD, BASELINE = "PushGraspGain-v0", "GraspOnly-v0"
TARGETS = (  # (family, metric, at least)
    ("random", "completion", 0.95),
    ("random", "grasp_success", 0.80),
    ("random", "action_efficiency", 0.65),
    ("challenging", "completion", 0.85),
)
MARGIN = 0.30  # the method's challenging completion above grasp only's
LONE_CUBE_ACTIONS = 2


def method_runs(folder: Path, family: str, seeds: list[int] | None) -> dict[int, dict]:
    """The project's method's evaluations of ``family``, of ``seeds`` only where given."""
    return {seed: e for seed, e in evaluations(folder, METHOD, family).items() if seeds is None or seed in seeds}


def iqm(values: list[float]) -> tuple[float, float, float]:
    return interval_estimates({"runs": np.asarray(values, dtype=np.float64)})["runs"]


def lone_cube_ok(evaluation: dict) -> tuple[bool, int]:
    """Whether every episode grasped the cube within the allowed actions; the most actions taken."""
    episodes = evaluation["per_episode"]
    worst = max(episode["actions"] for episode in episodes)
    return all(episode["objects_grasped"] == 1 and episode["actions"] <= LONE_CUBE_ACTIONS for episode in episodes), worst


def verdict(value: float, target: float) -> str:
    return "met" if value >= target else f"missed by {100 * (target - value):.1f} points"


def target_lines(folder: Path, seeds: list[int] | None, label: str) -> list[str]:
    lines = [f"| {label}: family | metric | target | measured | verdict |", "| --- | --- | --- | --- | --- |"]
    for family, metric, target in TARGETS:
        runs = method_runs(folder, family, seeds)
        if not runs:
            lines.append(f"| {family} | {metric} | ≥ {100 * target:.0f} % | not evaluated | — |")
            continue
        estimate = iqm([e[metric] for e in runs.values()])
        lines.append(f"| {family} ({len(runs)} seed(s)) | {metric} | ≥ {100 * target:.0f} % | "
                     f"{format_interval(estimate)} | {verdict(estimate[0], target)} |")
    method = method_runs(folder, "challenging", seeds)
    baseline = evaluations(folder, BASELINE, "challenging")
    if method and baseline:
        ours, theirs = iqm([e["completion"] for e in method.values()]), iqm([e["completion"] for e in baseline.values()])
        gap = ours[0] - theirs[0]
        lines.append(f"| challenging | completion above {BASELINE} ({len(baseline)} seed(s): "
                     f"{format_interval(theirs)}) | ≥ {100 * MARGIN:.0f} points | {100 * gap:+.1f} points | "
                     f"{verdict(gap, MARGIN)} |")
    else:
        lines.append(f"| challenging | completion above {BASELINE} | ≥ {100 * MARGIN:.0f} points | "
                     f"{BASELINE} not evaluated | — |")
    for seed, evaluation in sorted(method_runs(folder, "lone_cube", seeds).items()):
        ok, worst = lone_cube_ok(evaluation)
        lines.append(f"| lone cube (seed {seed}, {evaluation['episodes']} episodes) | grasped within "
                     f"{LONE_CUBE_ACTIONS} actions | every episode | at most {worst} action(s) | "
                     f"{'met' if ok else 'missed'} |")
    return lines


FAMILIES = ("random", "covering", "gathering", "challenging", "lone_cube")


def per_seed_lines(folder: Path) -> list[str]:
    """A row per seed and family of the project's method: the evaluation's own means."""
    lines = ["| seed | family (episodes) | grasp success | completion | action efficiency | pushes per episode "
             "| objects lost per episode |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for family in FAMILIES:
        for seed, e in sorted(evaluations(folder, METHOD, family).items()):
            lines.append(f"| {seed} | {family} ({e['episodes']}) | {100 * e['grasp_success']:.1f} % | "
                         f"{100 * e['completion']:.1f} % | {100 * e['action_efficiency']:.1f} % | "
                         f"{e['pushes_per_episode']:.2f} | {e['objects_out_per_episode']:.2f} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default=str(Path(__file__).resolve().parent))
    parser.add_argument("--shipped", type=int, help="the seed shipped as the package's model")
    args = parser.parse_args()
    folder = Path(args.folder)
    lines = [f"# Issue 28's targets for {METHOD}", "", "Made by `targets.py` from the evaluation files of this folder.",
             "", *target_lines(folder, None, "IQM over seeds")]
    if args.shipped is not None:
        lines += ["", *target_lines(folder, [args.shipped], f"shipped model (seed {args.shipped})")]
    lines += ["", "Per seed and family:", "", *per_seed_lines(folder)]
    (folder / "targets.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
