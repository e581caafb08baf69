"""``sb3-pushgrasp evaluate``: the greedy policy on fresh seeds, the paper's metrics (docs/design.md §9)."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from collections.abc import Callable
from typing import Any

import numpy as np

from sb3_pushgrasp.callbacks.grasp_metrics import episode_scores
from sb3_pushgrasp.files import write_text_atomically
from sb3_pushgrasp.experiments.paths import portable_path

__all__ = ["EVAL_SEED_OFFSET", "EpisodeStats", "evaluate", "format_suite_table", "format_table", "load_model",
           "run_episodes", "summarize"]

EVAL_SEED_OFFSET = 1_000_000  # evaluation seeds start here: never used by a training run's resets
DEFAULT_OUTPUT = "evaluation.json"  # in the working directory


@dataclass
class EpisodeStats:
    """One evaluation episode."""

    seed: int
    num_objects: int
    objects_grasped: int
    actions: int
    pushes: int
    grasps: int
    grasp_successes: int
    grasped_shapes: list[str]
    objects_out: int = 0


def load_model(model_path: str, env: Any = None, device: str = "auto") -> Any:
    """A saved PushGraspDQN; ``ValueError`` where the file is missing, unreadable or does not fit ``env``."""
    from sb3_pushgrasp.dqn import PushGraspDQN

    model = PushGraspDQN.load(model_path, device=device)  # ValueError naming the file where it cannot
    if env is not None:
        model_obs = {k: (v.shape, v.dtype) for k, v in getattr(model.observation_space, "spaces", {}).items()}
        env_obs = {k: (v.shape, v.dtype) for k, v in getattr(env.observation_space, "spaces", {}).items()}
        if model_obs != env_obs or model.action_space != env.action_space:
            raise ValueError(f"model {model_path!r} does not fit the env: model observations {model_obs}, actions "
                             f"{model.action_space}; env observations {env_obs}, actions {env.action_space}")
    return model


def _episode_options(scene: Any, k: int, episode_seed: int) -> dict[str, Any] | None:
    """Reset options of episode ``k`` for a fixed scene: as it is first, then jittered by the episode's seed."""
    if scene is None:
        return None
    from sb3_pushgrasp.sim.scenes import jitter_scene

    return {"scene": scene if k == 0 else jitter_scene(scene, np.random.default_rng(episode_seed))}


def print_episode(label: str) -> Callable[[int, int, EpisodeStats, list[EpisodeStats]], None]:
    """A progress printer for :func:`run_episodes`: one line per finished episode, flushed."""
    def show(k: int, total: int, stats: EpisodeStats, done: list[EpisodeStats]) -> None:
        attempts = sum(e.grasps for e in done)
        rate = sum(e.grasp_successes for e in done) / attempts if attempts else 0.0
        print(f"{label}episode {k + 1}/{total} (seed {stats.seed}): grasped {stats.objects_grasped}/{stats.num_objects} "
              f"in {stats.actions} actions ({stats.pushes} pushes); grasp success so far {rate:.1%}", flush=True)
    return show


def run_episodes(model: Any, env: Any, episodes: int, seed: int, max_actions: int = 1000, scene: Any = None,
                 on_episode: Callable[[int, int, EpisodeStats, list[EpisodeStats]], None] | None = None,
                 memory: bool = True, push_after: int | None = None, actor: Any = None,
                 pushes: str | None = None, grasps: str | None = None) -> list[EpisodeStats]:
    """Greedy episodes on seeds ``seed + EVAL_SEED_OFFSET + k``; each ends when the env says so.

    :param scene: a :class:`~sb3_pushgrasp.sim.scenes.SceneSpec` to play in every episode: as it
        is in the first, each object shifted by a seeded ±3 mm (``SCENE_JITTER``) in the others.
    :param on_episode: called after each episode with ``(k, episodes, its stats, all so far)``.
    :param memory: act through a :class:`~sb3_pushgrasp.experiments.failure_memory.FailureMemory` (no action
        repeated in a scene it did not change); ``False``: the bare greedy policy.
    :param push_after: the memory's best untried push after this many refused grasps in an unchanged
        scene (:class:`~sb3_pushgrasp.failure_memory.FailureMemory`); None (the protocol): off.
    :param actor: what acts instead of the protocol's ``GreedyActor(model, env, memory, push_after, pushes,
        grasps)``: ``reset()`` at each episode start, ``actor(obs) -> action``.
    :param pushes: which push that rule takes (``GreedyActor``'s; None: the model's).
    :param grasps: which grasps the memory chooses among (``GreedyActor``'s; None: the model's).
    """
    from sb3_pushgrasp.experiments.failure_memory import GreedyActor

    act = actor if actor is not None else GreedyActor(model, env, memory, push_after, pushes, grasps)
    results: list[EpisodeStats] = []
    for k in range(episodes):
        episode_seed = seed + EVAL_SEED_OFFSET + k
        obs, info = env.reset(seed=episode_seed, options=_episode_options(scene, k, episode_seed))
        act.reset()
        stats = EpisodeStats(episode_seed, int(info.get("num_objects", 0)), 0, 0, 0, 0, 0, [])
        for _ in range(max_actions):  # bounded even if an env never truncates
            obs, _, terminated, truncated, info = env.step(act(obs))
            stats.actions += 1
            if info["primitive"] == "push":
                stats.pushes += 1
            else:
                stats.grasps += 1
                stats.grasp_successes += int(bool(info["grasp_success"]))
                if info["grasp_success"]:
                    stats.grasped_shapes.append(str(info["grasped_shape"]))
            stats.objects_grasped = int(info["objects_grasped"])
            stats.objects_out = int(info["objects_out"])
            if terminated or truncated:
                break
        results.append(stats)
        if on_episode is not None:
            on_episode(k, episodes, stats, results)
    return results


def summarize(episodes: list[EpisodeStats]) -> dict[str, float]:
    """Grasp success, completion, action efficiency, actions and pushes per episode."""
    attempts = sum(e.grasps for e in episodes)
    scores = [episode_scores(e.num_objects, e.objects_grasped, e.actions) for e in episodes]
    return {
        "episodes": len(episodes),
        "grasp_success": sum(e.grasp_successes for e in episodes) / attempts if attempts else 0.0,
        "completion": float(np.mean([score["completion"] for score in scores])),
        "action_efficiency": float(np.mean([score["action_efficiency"] for score in scores])),
        "actions_per_episode": float(np.mean([e.actions for e in episodes])),
        "pushes_per_episode": float(np.mean([e.pushes for e in episodes])),
        "objects_out_per_episode": float(np.mean([e.objects_out for e in episodes])),
        "grasp_attempts": attempts,
    }


def format_table(summary: dict[str, float]) -> str:
    """A two-column text table of a summary."""
    rows = [("grasp success", f"{summary['grasp_success']:.1%}"), ("completion", f"{summary['completion']:.1%}"),
            ("action efficiency", f"{summary['action_efficiency']:.1%}"),
            ("actions per episode", f"{summary['actions_per_episode']:.1f}"),
            ("pushes per episode", f"{summary['pushes_per_episode']:.1f}"),
            ("objects out per episode", f"{summary['objects_out_per_episode']:.1f}"),
            ("episodes", f"{summary['episodes']}"), ("grasp attempts", f"{summary['grasp_attempts']}")]
    width = max(len(name) for name, _ in rows)
    return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def format_suite_table(per_file: dict[str, dict[str, float]], total: dict[str, float]) -> str:
    """A Markdown table: one row per scene file of a suite and a total row."""
    lines = ["| scene | episodes | grasp success | completion | actions / episode | pushes / episode | objects out / episode |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, row in [*per_file.items(), ("total", total)]:
        lines.append(f"| {name} | {row['episodes']} | {row['grasp_success']:.1%} | {row['completion']:.1%} | "
                     f"{row['actions_per_episode']:.1f} | {row['pushes_per_episode']:.1f} | "
                     f"{row['objects_out_per_episode']:.1f} |")
    return "\n".join(lines)


def env_settings(model_path: str, env_id: str | None, scenario: str | None,
                 env_overrides: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """Env id and keyword arguments for evaluating a model: its run.json, else the profile of its size."""
    from sb3_pushgrasp.experiments.train import read_run_file
    from sb3_pushgrasp.profiles import PROFILES

    run = read_run_file(model_path) or {}
    kwargs = dict(run.get("env_kwargs", {}))
    if not kwargs:
        model = load_model(model_path)
        size = model.observation_space["color"].shape[-1]
        match = [p for p in PROFILES.values() if p.heightmap_size == size]
        kwargs = dict(match[0].env_kwargs) if match else {"heightmap_size": size}
        kwargs["num_rotations"] = model.q_net.num_rotations
    kwargs.update(env_overrides or {})
    if scenario is not None:
        kwargs["scenario"] = scenario
    return env_id or run.get("env_id", "PushGrasp-v0"), kwargs


def _scene_files(scenario: str | None) -> list[str]:
    """The scene files an evaluation plays one by one (its family's, from the registry: the whole
    suite for ``"challenging"``, one file for a file path), none for a drawn family."""
    from sb3_pushgrasp.sim.scene_families import scene_family

    return [] if scenario is None else scene_family(scenario).files()


def evaluate(model_path: str, env_id: str | None = None, scenario: str | None = None, episodes: int = 30, seed: int = 0,
             output: str | None = None, env_overrides: dict[str, Any] | None = None, device: str = "auto",
             progress: bool = False, memory: bool = True, push_after: int | None = None,
             pushes: str | None = None, grasps: str | None = None) -> dict[str, Any]:
    """Evaluate a saved model; writes ``output`` (default: ``evaluation.json`` in the working directory,
    never beside the model, which for the shipped one is inside the installed package).

    :param scenario: the env's scenario (default: the model's). A scene file plays ``episodes``
        times, jittered after the first; ``"challenging"`` plays every file of the shipped suite
        ``episodes`` times and adds ``per_file`` summaries.
    :param progress: print a line per episode.
    :param memory: act through a :class:`~sb3_pushgrasp.experiments.failure_memory.FailureMemory` (the
        protocol of docs/design.md §9; recorded as ``failure_memory``); ``False``: the bare greedy policy.
    :param push_after: see :func:`run_episodes`; recorded as ``push_after_failed_grasps`` where set.
    :param pushes: see :func:`run_episodes`; recorded as ``memory_pushes`` where set.
    :param grasps: see :func:`run_episodes`; recorded as ``memory_grasps`` where set.
    """
    from sb3_pushgrasp.experiments.train import make_env
    from sb3_pushgrasp.sim.scene_files import read_scene_file

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    files = _scene_files(scenario)
    env_id, kwargs = env_settings(model_path, env_id, files[0] if files else scenario, env_overrides)
    env = make_env(env_id, kwargs)
    per_file: dict[str, dict[str, float]] = {}
    try:
        model = load_model(model_path, env, device)
        if files:
            stats = []
            for path in files:
                name = os.path.splitext(os.path.basename(path))[0]
                shown = print_episode(f"{name}: ") if progress else None
                file_stats = run_episodes(model, env, episodes, seed, scene=read_scene_file(path), on_episode=shown,
                                          memory=memory, push_after=push_after, pushes=pushes, grasps=grasps)
                per_file[name] = summarize(file_stats)
                stats += file_stats
        else:
            stats = run_episodes(model, env, episodes, seed, on_episode=print_episode("") if progress else None,
                                 memory=memory, push_after=push_after, pushes=pushes, grasps=grasps)
    finally:
        env.close()
    if files:  # the first file's path, as run files name paths (never a machine's absolute path)
        kwargs = {**kwargs, "scenario": portable_path(kwargs["scenario"])}
    result = {"model": portable_path(model_path), "env_id": env_id, "env_kwargs": kwargs, "seed": seed,
              "scenario": scenario, "failure_memory": memory, **summarize(stats),
              "per_episode": [asdict(s) for s in stats]}
    if push_after is not None:
        result["push_after_failed_grasps"] = push_after
    if pushes is not None:
        result["memory_pushes"] = pushes
    if grasps is not None:
        result["memory_grasps"] = grasps
    if len(files) > 1:
        result["per_file"] = per_file
    output = output or DEFAULT_OUTPUT
    write_text_atomically(output, json.dumps(result, indent=2, default=str))  # a crash keeps an older one whole
    result["output"] = output
    return result
