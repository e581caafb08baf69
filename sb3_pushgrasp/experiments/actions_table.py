"""``sb3-pushgrasp actions``: what a run did, block by block, from its ``actions.csv``.

Per block of actions: grasp attempts and their success, the share of pushes and of pushes that
were rewarded, and the share of actions that repeat a grasp which just failed (same primitive,
rotation and pixel on the next action); with the run's ``monitor.csv``, the episodes that ended in
the block and the share of them that cleared the table (every placed object grasped). These show
a policy stuck on one failing grasp, or one that keeps pushing, long before the rolling success
says why it is low.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_pushgrasp.experiments.plot import grasp_curve, read_actions, run_label

__all__ = ["action_blocks", "episode_ends", "first_step_at", "format_action_blocks", "format_run_summaries",
           "plot_action_blocks"]


LINE_STYLES = ("-", "--", ":", "-.")


def _same_action(a: dict[str, str], b: dict[str, str]) -> bool:
    return all(a[key] == b[key] for key in ("primitive", "rotation", "pixel_row", "pixel_col"))


def _monitor_episodes(log_dir: str) -> list[dict[str, str]] | None:
    """The episode rows of the run's ``monitor.csv``; None without the file."""
    path = os.path.join(log_dir, "monitor.csv")
    if not os.path.isfile(path):
        return None
    with open(path, newline="", encoding="utf-8") as handle:
        next(handle)  # SB3's JSON header line
        return list(csv.DictReader(handle))


def episode_ends(log_dir: str) -> list[tuple[int, bool]] | None:
    """``(last step, cleared)`` of each episode in the run's ``monitor.csv`` (one env: the steps are
    the running sum of episode lengths; cleared: every placed object grasped); None without the file."""
    episodes = _monitor_episodes(log_dir)
    if episodes is None:
        return None
    ends = np.cumsum([int(e["l"]) for e in episodes])
    return [(int(end), int(e["objects_grasped"]) == int(e["num_objects"])) for end, e in zip(ends, episodes, strict=True)]


def minutes_at_step(log_dir: str, step: int) -> float | None:
    """Wall-clock minutes from the run's start to ``step``, interpolated between the episode ends
    of ``monitor.csv`` (its ``t``, seconds); None without the file or past its last episode."""
    episodes = _monitor_episodes(log_dir)
    if not episodes:
        return None
    ends = np.cumsum([0] + [int(e["l"]) for e in episodes])
    if step > ends[-1]:
        return None
    return float(np.interp(step, ends, [0.0] + [float(e["t"]) for e in episodes])) / 60.0


def action_blocks(rows: Sequence[dict[str, str]], block: int = 250,
                  episodes: Sequence[tuple[int, bool]] | None = None) -> list[dict[str, Any]]:
    """One summary per ``block`` consecutive rows of ``actions.csv``: ``first``/``last`` step,
    ``actions``, ``grasps``, ``grasp_success`` (None without grasps), ``push_share``,
    ``rewarded_push_share`` (pushes with reward > 0, of all pushes; None without pushes) and
    ``repeat_after_failed_grasp`` (of all actions); with ``episodes`` (:func:`episode_ends`),
    ``episodes_ended`` in the block and ``cleared`` (their share that cleared the table; None
    without an ending)."""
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
        if episodes is not None:
            first, last = blocks[-1]["first"], blocks[-1]["last"]
            ended = [cleared for end, cleared in episodes if first <= end <= last]
            blocks[-1].update(episodes_ended=len(ended), cleared=sum(ended) / len(ended) if ended else None)
    return blocks


def _percent(value: float | None) -> str:
    return "—" if value is None else f"{value:.0%}"


def _action_cells(entry: dict[str, Any]) -> str:
    """The grasps, grasp success, pushes and rewarded pushes cells of a block, each closed by ``|``."""
    return (f"{entry['grasps']} | {_percent(entry['grasp_success'])} | {_percent(entry['push_share'])} | "
            f"{_percent(entry['rewarded_push_share'])} |")


def format_action_blocks(log_dir: str, block: int = 250) -> str:
    """A Markdown table of :func:`action_blocks` for one run folder."""
    episodes = episode_ends(log_dir)
    header = "| actions | grasps | grasp success | pushes | rewarded pushes | repeats of a failed grasp |"
    if episodes is not None:
        header += " episodes ended | tables cleared |"
    lines = [f"{log_dir}", "", header, "|" + " --- |" * header.count(" | ") + " --- |"]
    for entry in action_blocks(read_actions(log_dir), block, episodes):
        line = f"| {entry['first']}–{entry['last']} | {_action_cells(entry)} {_percent(entry['repeat_after_failed_grasp'])} |"
        if episodes is not None:
            line += f" {entry['episodes_ended']} | {_percent(entry['cleared'])} |"
        lines.append(line)
    return "\n".join(lines)


def first_step_at(rows: Sequence[dict[str, str]], rate: float, window: int = 200) -> int | None:
    """The first step at which the rolling grasp success over a full ``window`` of attempts
    reaches ``rate``; None where it never does."""
    steps, success = grasp_curve(list(rows), window)
    reached = np.nonzero(success[window - 1:] >= rate)[0]
    return int(steps[window - 1 + reached[0]]) if len(reached) else None


def format_run_summaries(log_dirs: Sequence[str], last: int = 1000, rate: float = 0.7, window: int = 200) -> str:
    """A Markdown table, one row per run: its actions, and over its ``last`` actions the figures of
    :func:`action_blocks`; then the first step at which the rolling success over ``window``
    attempts reached ``rate`` (:func:`first_step_at`) and the minute of the run it came at
    (:func:`minutes_at_step`)."""
    if last < 1:
        raise ValueError(f"last must be >= 1 action, got {last}")
    lines = [f"| run | actions | grasps (last {last}) | grasp success | pushes | rewarded pushes | episodes ended | "
             f"tables cleared | rolling success ≥ {rate:.0%} from step |", "|" + " --- |" * 9]
    for log_dir in log_dirs:
        rows = read_actions(log_dir)
        entry = action_blocks(rows[-last:], last, episode_ends(log_dir) or [])[0]
        first = first_step_at(rows, rate, window)
        minutes = None if first is None else minutes_at_step(log_dir, first)
        reached = "—" if first is None else f"{first}" + ("" if minutes is None else f" (minute {minutes:.0f})")
        lines.append(f"| {log_dir} | {len(rows)} | {_action_cells(entry)} {entry['episodes_ended']} | "
                     f"{_percent(entry['cleared'])} | {reached} |")
    return "\n".join(lines)


def _seed(log_dir: str) -> Any:
    """The seed in the run's ``run.json``, or None."""
    from sb3_pushgrasp.experiments.train import read_run_file

    return (read_run_file(os.path.join(log_dir, "model.zip")) or {}).get("seed")


def plot_action_blocks(log_dirs: Sequence[str], output: str, block: int = 250,
                       labels: Sequence[str] | None = None) -> str:
    """One PNG, two panels over training steps: the share of actions that were pushes, and grasp
    success, per ``block`` actions (a point at each block's last step), one line per run; runs of
    one label (default: the env id) share a colour."""
    if labels is not None and len(labels) != len(log_dirs):
        raise ValueError(f"labels must name every run: {len(labels)} labels for {len(log_dirs)} runs")
    from sb3_pushgrasp.experiments.figures import label_colour, pyplot

    plt = pyplot()
    figure, (pushes, grasps) = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    colours: dict[str, str] = {}
    runs_drawn: dict[str, int] = {}
    for k, log_dir in enumerate(log_dirs):
        blocks = action_blocks(read_actions(log_dir), block)
        ends = [entry["last"] for entry in blocks]
        label, seed = run_label(log_dir) if labels is None else labels[k], _seed(log_dir)
        style = {"color": label_colour(label, colours), "marker": "o", "ms": 3,
                 "ls": LINE_STYLES[runs_drawn.get(label, 0) % len(LINE_STYLES)],
                 "label": label if seed is None else f"{label} seed {seed}"}
        runs_drawn[label] = runs_drawn.get(label, 0) + 1
        pushes.plot(ends, [100 * entry["push_share"] for entry in blocks], **style)
        success = [np.nan if entry["grasp_success"] is None else 100 * entry["grasp_success"] for entry in blocks]
        grasps.plot(ends, success, **style)
    for axis, title, ylabel in ((pushes, "Pushes", "pushes, share of actions (%)"),
                                (grasps, "Grasp success", "grasp success (%)")):
        axis.set_xlabel("training step (actions)")
        axis.set_ylabel(ylabel)
        axis.set_ylim(0, 100)
        axis.grid(alpha=0.3)
        axis.set_title(f"{title} per {block} actions")
    # beside the panels, not on them: a grid's runs fill the whole height of the success panel
    grasps.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    figure.tight_layout()
    figure.savefig(output, bbox_inches="tight")
    plt.close(figure)
    return output
