"""``sb3-pushgrasp ablation``: the four methods of the paper's Fig. 5 at one budget, evaluated and plotted.

Each method trains in ``<log_dir>/<env id>``. A method whose folder already holds a finished
``model.zip`` of the same env, profile and budget is reused rather than retrained, and one that
holds only checkpoints resumes from the newest; so the methods can train in separate processes
(``--methods``) and one last call evaluates and plots them all.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["METHODS", "ablation", "format_ablation", "learning_speed", "reusable_run", "train_or_reuse"]

THRESHOLD = 0.8  # the rolling grasp success whose first crossing measures how fast a method learns
WINDOW = 200  # grasp attempts in the rolling success

# env id -> (label, the paper's grasp success in %)
METHODS = {
    "PushGrasp-v0": ("dual view, push + grasp, piecewise reward (ours)", 83.5),
    "PushGraspSingleView-v0": ("single view", 76.1),
    "GraspOnly-v0": ("grasp only", 57.3),
    "PushGraspSingleReward-v0": ("single reward", 78.5),
}


def reusable_run(run_dir: str, env_id: str, profile: str, timesteps: int) -> bool:
    """Whether ``run_dir`` holds a finished ``model.zip`` trained on ``env_id`` at ``profile`` for ``timesteps``."""
    record_path = os.path.join(run_dir, "run.json")
    if not (os.path.isfile(os.path.join(run_dir, "model.zip")) and os.path.isfile(record_path)):
        return False
    from sb3_pushgrasp.experiments.train import read_run_file

    record = read_run_file(os.path.join(run_dir, "model.zip")) or {}
    return (record.get("env_id"), record.get("profile"), record.get("timesteps")) == (env_id, profile, timesteps)


def learning_speed(run_dir: str, threshold: float = THRESHOLD, window: int = WINDOW) -> dict[str, Any]:
    """From ``actions.csv``: the final rolling success over ``window`` grasp attempts, and the first
    training step where a full window reached ``threshold`` (None if it never did)."""
    from sb3_pushgrasp.experiments.plot import grasp_curve, read_actions

    steps, rate = grasp_curve(read_actions(run_dir), window)
    full = np.arange(1, len(rate) + 1) >= window
    crossed = np.nonzero(full & (rate >= threshold))[0]
    return {"final_rolling_success": float(rate[-1]) if len(rate) else 0.0,
            "steps_to_threshold": int(steps[crossed[0]]) if len(crossed) else None}


def train_or_reuse(env_id: str, config_path: str, profile: str, budget: int, seed: int, run_dir: str,
                   env_overrides: dict[str, Any] | None = None, policy_overrides: dict[str, Any] | None = None,
                   algorithm_overrides: dict[str, Any] | None = None, progress_seconds: float | None = 30.0,
                   verbose: int = 0) -> str:
    """The ``model.zip`` of ``run_dir``: reused when finished for this env, profile and budget,
    else trained, resuming from the newest checkpoint if there is one. An interrupted run raises
    ``KeyboardInterrupt`` (its checkpoint is saved)."""
    from sb3_pushgrasp.experiments.train import latest_checkpoint, train

    if reusable_run(run_dir, env_id, profile, budget):
        print(f"{env_id}: reusing the finished run in {run_dir}")
        return os.path.join(run_dir, "model.zip")
    trained = train(env_id, config_path, profile, budget, seed, run_dir, resume=latest_checkpoint(run_dir) is not None,
                    env_overrides=env_overrides, policy_overrides=policy_overrides,
                    algorithm_overrides=algorithm_overrides, progress_seconds=progress_seconds, verbose=verbose)
    if trained.interrupted:
        raise KeyboardInterrupt(f"{run_dir} was interrupted")
    return trained.model_path


def ablation(log_dir: str = os.path.join("runs", "ablation"), timesteps: int | None = None, profile: str = "auto",
             seed: int = 0, episodes: int = 30, config_path: str | None = None,
             env_overrides: dict[str, Any] | None = None, policy_overrides: dict[str, Any] | None = None,
             algorithm_overrides: dict[str, Any] | None = None, verbose: int = 0,
             methods: Sequence[str] | None = None) -> dict[str, Any]:
    """Train (or reuse) and evaluate each method; writes ``ablation.md``, ``ablation.json`` and ``ablation.png``.

    :param methods: env ids of :data:`METHODS` to run (default: all four, in the paper's order).
    """
    from sb3_pushgrasp.experiments.config import default_config_path, load_config
    from sb3_pushgrasp.experiments.evaluate import evaluate
    from sb3_pushgrasp.experiments.plot import plot_runs
    from sb3_pushgrasp.experiments.train import resolve_profile

    chosen = list(METHODS) if methods is None else list(methods)
    unknown = [env_id for env_id in chosen if env_id not in METHODS]
    if unknown or not chosen:
        raise ValueError(f"unknown ablation methods {unknown or chosen!r}; allowed: {', '.join(METHODS)}")
    profile = resolve_profile(profile)
    path = config_path or str(default_config_path(profile))
    results: dict[str, Any] = {}
    for env_id in chosen:
        run_dir = os.path.join(log_dir, env_id)
        budget = int(timesteps if timesteps is not None else load_config(path, env_id).n_timesteps)
        model_path = train_or_reuse(env_id, path, profile, budget, seed, run_dir, env_overrides, policy_overrides,
                                    algorithm_overrides, verbose=verbose)
        print(f"{env_id}: evaluating on {episodes} episodes", flush=True)
        summary = evaluate(model_path, env_id, episodes=episodes, seed=seed, env_overrides=env_overrides,
                           output=os.path.join(run_dir, "evaluation.json"), progress=True)
        results[env_id] = {key: summary[key] for key in ("grasp_success", "completion", "action_efficiency",
                                                         "actions_per_episode", "grasp_attempts")}
        results[env_id]["timesteps"] = budget
        results[env_id].update(learning_speed(run_dir))
    run_dirs = [os.path.join(log_dir, env_id) for env_id in chosen]
    plot_runs(run_dirs, os.path.join(log_dir, "ablation.png"), labels=[METHODS[env_id][0] for env_id in chosen],
              title="Fig. 5: grasp success during training")
    with open(os.path.join(log_dir, "ablation.md"), "w", encoding="utf-8") as handle:
        handle.write(format_ablation(results) + "\n")
    with open(os.path.join(log_dir, "ablation.json"), "w", encoding="utf-8") as handle:
        json.dump(results, handle, indent=2)
    return results


def format_ablation(results: dict[str, Any]) -> str:
    """Markdown: each method's evaluated grasp success beside the paper's, and how fast it learnt."""
    lines = [f"| method | env id | steps | grasp success (ours) | grasp success (paper) | completion | action efficiency "
             f"| rolling success at the end | first step at {THRESHOLD:.0%} rolling |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for env_id, row in results.items():
        label, paper = METHODS[env_id]
        reached = row["steps_to_threshold"]
        lines.append(f"| {label} | `{env_id}` | {row['timesteps']} | {row['grasp_success']:.1%} | {paper:.1f}% | "
                     f"{row['completion']:.1%} | {row['action_efficiency']:.1%} | "
                     f"{row['final_rolling_success']:.1%} | {'never' if reached is None else reached} |")
    return "\n".join(lines)
