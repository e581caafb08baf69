"""``sb3-pushgrasp generalization``: the paper's Table I protocol on a trained model.

Groups 1U+5K, 3U+3K and 5U+1K; the novel shapes triangle, semicircle and cylinder each appear
``appearances`` (30) times per group, assigned in turn to the novel slots of successive scenes;
the known shapes are drawn at random. Each scene is played greedily until the env ends it.

The paper says only that the six objects are "placed in the working space"; ``arrangement`` picks
how: ``scattered`` (apart, the default), ``gathering`` (one cluster, 2 mm gaps) or ``packed``
(groups 0.5 mm apart, the challenging arrangements).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from sb3_pushgrasp.sim.scene_spec import SceneSpec

__all__ = ["ARRANGEMENTS", "GROUPS", "NOVEL", "PAPER_TABLE", "format_activity", "format_aims", "format_generalization",
           "generalization", "schedule", "table_scene"]

NOVEL = ("triangle", "semicircle", "cylinder")
GROUPS = ((1, 5), (3, 3), (5, 1))
ARRANGEMENTS = ("scattered", "gathering", "packed")
PAPER_TABLE = {  # Table I of the paper: "our method" row per group, successes out of 30
    "1U+5K": (11, 14, 17), "3U+3K": (6, 10, 14), "5U+1K": (5, 6, 12),
}


def schedule(novel_per_scene: int, appearances: int) -> list[list[str]]:
    """Novel shapes of each scene so that every novel shape appears exactly ``appearances`` times."""
    slots = [NOVEL[k % len(NOVEL)] for k in range(appearances * len(NOVEL))]
    scenes = math.ceil(len(slots) / novel_per_scene)
    return [slots[k * novel_per_scene:(k + 1) * novel_per_scene] for k in range(scenes)]


def _check_arrangement(arrangement: str) -> None:
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"arrangement must be one of {', '.join(ARRANGEMENTS)}, got {arrangement!r}")


def table_scene(rng: np.random.Generator, shapes: list[str], arrangement: str = "scattered") -> SceneSpec:
    """One Table I scene: exactly ``shapes``, in random order, laid out by ``arrangement``."""
    from sb3_pushgrasp.sim.scenes import gathering_scene, packed_scene, scattered_scene
    from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS

    _check_arrangement(arrangement)
    if arrangement == "scattered":
        return scattered_scene(rng, shapes)
    ordered = [shapes[int(k)] for k in rng.permutation(len(shapes))]
    build = gathering_scene if arrangement == "gathering" else packed_scene
    return build(rng, ordered, DEFAULT_BOUNDS)


def generalization(model_path: str, appearances: int = 30, seed: int = 0,
                   env_overrides: dict[str, Any] | None = None, progress: bool = False,
                   activity: dict[str, dict[str, int]] | None = None, memory: bool = True,
                   arrangement: str = "scattered",
                   aims: dict[str, dict[str, dict[str, int]]] | None = None) -> dict[str, dict[str, list[int]]]:
    """``{group: {shape: [successes, appearances]}}`` for every group of the paper: novel objects
    grasped before their scene ended.

    :param progress: print a line per scene.
    :param memory: act through a :class:`~sb3_pushgrasp.experiments.failure_memory.FailureMemory` (the
        evaluation protocol, docs/design.md §9); ``False``: the bare greedy policy.
    :param activity: if given, filled with ``{group: {"scenes", "actions", "pushes", "grasps",
        "objects_out"}}``, totals over the group's scenes: how the scenes were spent, which the
        paper's table does not show.
    :param arrangement: how each scene's six objects are laid out (:data:`ARRANGEMENTS`).
    :param aims: if given, filled with ``{group: {shape: {"attempts", "held", "first_held"}}}``, the
        grasps aimed at the shape's objects (the object under the grasp pixel, info
        ``target_object``), those that held the object aimed at, and the objects held by the first
        grasp aimed at them: a stricter count than grasped at all (:func:`format_aims`).
    """
    from sb3_pushgrasp.experiments.evaluate import EVAL_SEED_OFFSET, env_settings, load_model
    from sb3_pushgrasp.experiments.train import make_env
    from sb3_pushgrasp.experiments.failure_memory import GreedyActor
    from sb3_pushgrasp.sim.objects import shape_names

    if appearances < 1:
        raise ValueError(f"appearances must be >= 1, got {appearances}")
    _check_arrangement(arrangement)  # before the env and the model load
    env_id, kwargs = env_settings(model_path, None, None, env_overrides)
    env = make_env(env_id, kwargs)
    rng = np.random.default_rng(seed + EVAL_SEED_OFFSET)
    known = shape_names(novel=False)
    table: dict[str, dict[str, list[int]]] = {}
    try:
        model = load_model(model_path, env)
        act = GreedyActor(model, env, memory)
        for novel_count, known_count in GROUPS:
            group = f"{novel_count}U+{known_count}K"
            counts = {shape: [0, 0] for shape in NOVEL}
            spent = {"scenes": 0, "actions": 0, "pushes": 0, "grasps": 0, "objects_out": 0}
            aimed = {shape: {"attempts": 0, "held": 0, "first_held": 0} for shape in NOVEL}
            scenes = schedule(novel_count, appearances)
            for index, novel_shapes in enumerate(scenes):
                shapes = novel_shapes + [known[int(k)] for k in rng.integers(len(known), size=known_count)]
                obs, _ = env.reset(seed=int(rng.integers(1 << 31)), options={"scene": table_scene(rng, shapes, arrangement)})
                act.reset()
                for shape in novel_shapes:
                    counts[shape][1] += 1
                _play_scene(env, act, obs, counts, spent, aimed)
                if progress:
                    found = ", ".join(f"{shape} {k}/{n}" for shape, (k, n) in counts.items())
                    print(f"{group} scene {index + 1}/{len(scenes)}: novel shapes grasped so far {found}", flush=True)
            table[group] = counts
            if activity is not None:
                activity[group] = spent
            if aims is not None:
                aims[group] = aimed
    finally:
        env.close()
    return table


def _play_scene(env: Any, act: Any, obs: Any, counts: dict[str, list[int]], spent: dict[str, int],
                aimed: dict[str, dict[str, int]]) -> None:
    """Play one scene greedily until the env ends it, adding to ``counts``, ``spent`` and ``aimed``."""
    tried: set[str] = set()  # objects a grasp has aimed at in this scene
    for _ in range(1000):  # bounded; the env truncates much earlier
        obs, _, terminated, truncated, info = env.step(act(obs))
        if info["grasp_success"] and info["grasped_shape"] in counts:
            counts[info["grasped_shape"]][0] += 1
        _count_action(spent, info)
        _count_aim(aimed, tried, info)
        if terminated or truncated:
            break
    spent["scenes"] += 1
    spent["objects_out"] += int(info["objects_out"])


def _count_action(spent: dict[str, int], info: dict[str, Any]) -> None:
    spent["actions"] += 1
    spent["pushes" if info["primitive"] == "push" else "grasps"] += 1


def _count_aim(aimed: dict[str, dict[str, int]], tried: set[str], info: dict[str, Any]) -> None:
    """Count a grasp aimed at a novel object: held or not, and whether it was the first at it."""
    from sb3_pushgrasp.sim.scene_spec import object_shape

    target = info.get("target_object")
    shape = object_shape(target)
    if info["primitive"] != "grasp" or shape not in aimed:
        return
    held = int(bool(info["grasp_success"]) and info["grasped_object"] == target)
    aimed[shape]["attempts"] += 1
    aimed[shape]["held"] += held
    if target not in tried:
        tried.add(target)
        aimed[shape]["first_held"] += held


def format_aims(aims: dict[str, dict[str, dict[str, int]]], table: dict[str, dict[str, list[int]]]) -> str:
    """Markdown table per group and shape: objects held by the first grasp aimed at them (of the
    appearances), and all grasps aimed at the shape's objects with those that held (per attempt)."""
    lines = ["| Test group | shape | held at the first grasp aimed at it | grasps aimed at it | held | per grasp |",
             "| --- | --- | --- | --- | --- | --- |"]
    for group, shapes in aims.items():
        for shape in NOVEL:
            counted, appearances = shapes[shape], table[group][shape][1]
            rate = f"{100 * counted['held'] / counted['attempts']:.0f} %" if counted["attempts"] else "-"
            lines.append(f"| {group} | {shape} | {counted['first_held']}/{appearances} | {counted['attempts']} "
                         f"| {counted['held']} | {rate} |")
    return "\n".join(lines)


def format_activity(activity: dict[str, dict[str, int]]) -> str:
    """Markdown table: actions, pushes, grasps and objects lost per scene of each group."""
    lines = ["| Test group | scenes | actions per scene | pushes | grasps | objects lost |",
             "| --- | --- | --- | --- | --- | --- |"]
    for group, spent in activity.items():
        per_scene = {key: spent[key] / max(spent["scenes"], 1) for key in ("actions", "pushes", "grasps", "objects_out")}
        lines.append(f"| {group} | {spent['scenes']} | {per_scene['actions']:.1f} | {per_scene['pushes']:.1f} "
                     f"| {per_scene['grasps']:.1f} | {per_scene['objects_out']:.1f} |")
    return "\n".join(lines)


def format_generalization(table: dict[str, dict[str, list[int]]]) -> str:
    """Markdown table in the paper's layout (k/n), with the paper's own row beside each group."""
    lines = ["| Test group | Triangle | Semicircle | Cylinder |", "| --- | --- | --- | --- |"]
    for group, counts in table.items():
        ours = " | ".join(f"{counts[s][0]}/{counts[s][1]}" for s in NOVEL)
        paper = " | ".join(f"{k}/30" for k in PAPER_TABLE[group])
        lines.append(f"| {group} (ours) | {ours} |")
        lines.append(f"| {group} (paper, our method) | {paper} |")
    return "\n".join(lines)
