"""``sb3-pushgrasp actions``: what a run did, block by block, from its ``actions.csv``.

Per block of actions: grasp attempts and their success, the share of pushes and of pushes that
were rewarded, and the share of actions that repeat a grasp which just failed (same primitive,
rotation and pixel on the next action). These show a policy stuck on one failing grasp, or one
that keeps pushing, long before the rolling success says why it is low.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sb3_pushgrasp.experiments.plot import read_actions

__all__ = ["action_blocks", "format_action_blocks"]


def _same_action(a: dict[str, str], b: dict[str, str]) -> bool:
    return all(a[key] == b[key] for key in ("primitive", "rotation", "pixel_row", "pixel_col"))


def action_blocks(rows: Sequence[dict[str, str]], block: int = 250) -> list[dict[str, Any]]:
    """One summary per ``block`` consecutive rows of ``actions.csv``: ``first``/``last`` step,
    ``actions``, ``grasps``, ``grasp_success`` (None without grasps), ``push_share``,
    ``rewarded_push_share`` (pushes with reward > 0, of all pushes; None without pushes) and
    ``repeat_after_failed_grasp`` (of all actions)."""
    if block < 1:
        raise ValueError(f"block must be >= 1 action, got {block}")
    blocks = []
    for start in range(0, len(rows), block):
        part = rows[start:start + block]
        grasps = [r for r in part if r["primitive"] == "grasp"]
        pushes = [r for r in part if r["primitive"] == "push"]
        repeats = sum(1 for k, row in enumerate(part, start) if k > 0 and rows[k - 1]["primitive"] == "grasp"
                      and rows[k - 1]["grasp_success"] == "False" and _same_action(rows[k - 1], row))
        blocks.append({
            "first": int(part[0]["step"]), "last": int(part[-1]["step"]), "actions": len(part),
            "grasps": len(grasps),
            "grasp_success": sum(r["grasp_success"] == "True" for r in grasps) / len(grasps) if grasps else None,
            "push_share": len(pushes) / len(part),
            "rewarded_push_share": sum(float(r["reward"]) > 0 for r in pushes) / len(pushes) if pushes else None,
            "repeat_after_failed_grasp": repeats / len(part),
        })
    return blocks


def _percent(value: float | None) -> str:
    return "—" if value is None else f"{value:.0%}"


def format_action_blocks(log_dir: str, block: int = 250) -> str:
    """A Markdown table of :func:`action_blocks` for one run folder."""
    lines = [f"{log_dir}", "", "| actions | grasps | grasp success | pushes | rewarded pushes | repeats of a failed grasp |",
             "| --- | --- | --- | --- | --- | --- |"]
    for entry in action_blocks(read_actions(log_dir), block):
        lines.append(f"| {entry['first']}–{entry['last']} | {entry['grasps']} | {_percent(entry['grasp_success'])} | "
                     f"{_percent(entry['push_share'])} | {_percent(entry['rewarded_push_share'])} | "
                     f"{_percent(entry['repeat_after_failed_grasp'])} |")
    return "\n".join(lines)
