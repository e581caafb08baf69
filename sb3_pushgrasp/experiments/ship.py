"""``sb3-pushgrasp ship``: make the best of several finished runs the package's model.

The choice reads training logs only (each run's ``actions.csv``), never an evaluation: the run with
the highest final rolling grasp success (the last 200 grasp attempts of training), ties broken by
the earlier first step at 80 % rolling success, then by the lower seed. Its ``model.zip`` and
``run.json`` are copied beside each other (by default over :data:`~sb3_pushgrasp.experiments.shipped.SHIPPED_MODEL`),
the ``run.json`` extended with how it was chosen.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

from sb3_pushgrasp.envs.registration import METHOD_ENV_ID
from sb3_pushgrasp.experiments.paths import portable_path
from sb3_pushgrasp.files import write_atomically, write_text_atomically

__all__ = ["SELECTION_RULE", "choose_run", "format_candidates", "ship"]

SELECTION_RULE = ("highest final rolling grasp success in training (last 200 grasp attempts), "
                  "then earlier first step at 80 %, then lower seed")


def _candidate(run_dir: str) -> dict[str, Any]:
    """One finished run's training-time scores; ``ValueError`` naming the folder if it is not finished."""
    from sb3_pushgrasp.dqn import PushGraspDQN
    from sb3_pushgrasp.experiments.ablation import learning_speed
    from sb3_pushgrasp.experiments.train import read_run_file

    model = os.path.join(run_dir, "model.zip")
    if not os.path.isfile(model):
        raise ValueError(f"{run_dir} holds no model.zip: only finished runs can be shipped")
    PushGraspDQN.load(model, device="cpu")  # a cut-short or foreign file: ValueError naming it, before it is copied
    run = read_run_file(model)
    if run is None:
        raise ValueError(f"{run_dir} holds no run.json beside its model.zip")
    if not os.path.isfile(os.path.join(run_dir, "actions.csv")):
        raise ValueError(f"{run_dir} holds no actions.csv: the choice reads the training log")
    speed = learning_speed(run_dir)
    return {"run_dir": portable_path(run_dir), "env_id": run.get("env_id"), "profile": run.get("profile"),
            "seed": run.get("seed"), "run": run, **speed}


def _rank_key(candidate: dict[str, Any]) -> tuple[float, float, int]:
    reached = candidate["steps_to_threshold"]
    return (-candidate["final_rolling_success"], float("inf") if reached is None else reached,
            int(candidate["seed"] or 0))


def choose_run(run_dirs: list[str], env_id: str = METHOD_ENV_ID) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``(chosen, candidates best first)`` among finished runs of ``env_id`` that share one profile.

    Each candidate: ``run_dir``, ``env_id``, ``profile``, ``seed``, ``run`` (its run.json),
    ``final_rolling_success`` (fraction) and ``steps_to_threshold`` (actions, or None).
    """
    if not run_dirs:
        raise ValueError("no run folders given: name the finished runs to choose from")
    candidates = [_candidate(run_dir) for run_dir in run_dirs]
    for candidate in candidates:
        if candidate["env_id"] != env_id:
            raise ValueError(f"{candidate['run_dir']} trained {candidate['env_id']!r}, not {env_id!r} "
                             "(pass --env-id to ship another method)")
    profiles = sorted({str(candidate["profile"]) for candidate in candidates})
    if len(profiles) > 1:
        raise ValueError(f"the runs mix profiles {profiles}: choose among runs of one profile")
    ranked = sorted(candidates, key=_rank_key)
    return ranked[0], ranked


def ship(run_dirs: list[str], destination: str | None = None, env_id: str = METHOD_ENV_ID,
         made_by: str | None = None) -> dict[str, Any]:
    """Copy the chosen run's ``model.zip`` to ``destination`` (default: the shipped model's path)
    and its ``run.json`` beside it with ``selected_by`` and ``made_by`` (default: the equivalent
    command) set; returns that ``run.json``."""
    from sb3_pushgrasp.experiments.shipped import SHIPPED_MODEL

    chosen, ranked = choose_run(run_dirs, env_id)
    target = Path(destination) if destination else SHIPPED_MODEL
    if target.suffix != ".zip":
        raise ValueError(f"destination {str(target)!r} must be a .zip path (the model file)")
    target.parent.mkdir(parents=True, exist_ok=True)
    run = dict(chosen["run"])
    run["selected_by"] = {
        "rule": SELECTION_RULE,
        "source": chosen["run_dir"],
        "candidates": [{"run_dir": c["run_dir"], "seed": c["seed"], "final_rolling_success": c["final_rolling_success"],
                        "steps_to_threshold": c["steps_to_threshold"]} for c in ranked],
    }
    run["made_by"] = made_by or " ".join(["sb3-pushgrasp ship", *map(portable_path, run_dirs), "--env-id", env_id])
    with open(os.path.join(chosen["run_dir"], "model.zip"), "rb") as source:  # an interrupted copy keeps the old file
        write_atomically(target, lambda handle: shutil.copyfileobj(source, handle))
    write_text_atomically(target.parent / "run.json", json.dumps(run, indent=2) + "\n")
    return run


def format_candidates(run: dict[str, Any]) -> str:
    """Markdown table of a shipped run's candidates, best (the shipped one) first."""
    lines = ["| run | seed | final rolling grasp success | first step at 80 % |", "| --- | --- | --- | --- |"]
    for candidate in run["selected_by"]["candidates"]:
        reached = candidate["steps_to_threshold"]
        lines.append(f"| {candidate['run_dir']} | {candidate['seed']} | {candidate['final_rolling_success']:.1%} | "
                     f"{'never' if reached is None else reached} |")
    return "\n".join(lines)
