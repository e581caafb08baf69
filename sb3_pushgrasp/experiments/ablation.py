"""``sb3-pushgrasp ablation``: the four methods of the paper's Fig. 5 at one budget, evaluated and plotted."""

from __future__ import annotations

import json
import os
from typing import Any

__all__ = ["METHODS", "ablation", "format_ablation"]

# env id -> (label, the paper's grasp success in %)
METHODS = {
    "PushGrasp-v0": ("dual view, push + grasp, piecewise reward (ours)", 83.5),
    "PushGraspSingleView-v0": ("single view", 76.1),
    "GraspOnly-v0": ("grasp only", 57.3),
    "PushGraspSingleReward-v0": ("single reward", 78.5),
}


def ablation(log_dir: str = os.path.join("runs", "ablation"), timesteps: int | None = None, profile: str = "auto",
             seed: int = 0, episodes: int = 30, config_path: str | None = None,
             env_overrides: dict[str, Any] | None = None, policy_overrides: dict[str, Any] | None = None,
             algorithm_overrides: dict[str, Any] | None = None, verbose: int = 0) -> dict[str, Any]:
    """Train and evaluate every method; writes ``ablation.md``, ``ablation.json`` and ``ablation.png``."""
    from sb3_pushgrasp.experiments.evaluate import evaluate
    from sb3_pushgrasp.experiments.plot import plot_runs
    from sb3_pushgrasp.experiments.train import train

    results: dict[str, Any] = {}
    runs = []
    for env_id in METHODS:
        run_dir = os.path.join(log_dir, env_id)
        trained = train(env_id, config_path, profile, timesteps, seed, run_dir, env_overrides=env_overrides,
                        policy_overrides=policy_overrides, algorithm_overrides=algorithm_overrides,
                        progress_bar=False, verbose=verbose)
        summary = evaluate(trained.model_path, env_id, episodes=episodes, seed=seed, env_overrides=env_overrides,
                           output=os.path.join(run_dir, "evaluation.json"))
        results[env_id] = {key: summary[key] for key in ("grasp_success", "completion", "action_efficiency",
                                                         "actions_per_episode", "grasp_attempts")}
        results[env_id]["timesteps"] = trained.timesteps
        runs.append(run_dir)
    labels = [METHODS[env_id][0] for env_id in METHODS]
    plot_runs(runs, os.path.join(log_dir, "ablation.png"), labels=labels, title="Fig. 5: grasp success during training")
    with open(os.path.join(log_dir, "ablation.md"), "w", encoding="utf-8") as handle:
        handle.write(format_ablation(results) + "\n")
    with open(os.path.join(log_dir, "ablation.json"), "w", encoding="utf-8") as handle:
        json.dump(results, handle, indent=2)
    return results


def format_ablation(results: dict[str, Any]) -> str:
    """Markdown: each method's evaluated grasp success beside the paper's."""
    lines = ["| method | env id | steps | grasp success (ours) | grasp success (paper) | completion | action efficiency |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for env_id, row in results.items():
        label, paper = METHODS[env_id]
        lines.append(f"| {label} | `{env_id}` | {row['timesteps']} | {row['grasp_success']:.1%} | {paper:.1f}% | "
                     f"{row['completion']:.1%} | {row['action_efficiency']:.1%} |")
    return "\n".join(lines)
