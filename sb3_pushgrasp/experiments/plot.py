"""``sb3-pushgrasp plot``: training curves (rolling grasp success versus action) from ``actions.csv`` logs."""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["grasp_curve", "plot_runs", "read_actions", "run_label"]


def read_actions(log_dir: str) -> list[dict[str, str]]:
    """Rows of a run's ``actions.csv``; ``ValueError`` where there is none."""
    path = os.path.join(log_dir, "actions.csv")
    if not os.path.isfile(path):
        raise ValueError(f"{log_dir!r} holds no actions.csv (is it a training run folder?)")
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def grasp_curve(rows: list[dict[str, str]], window: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, rolling success)`` over the last ``window`` grasp attempts, one point per attempt."""
    grasps = [(int(r["step"]), r["grasp_success"] == "True") for r in rows if r["primitive"] == "grasp"]
    if not grasps:
        return np.zeros(0), np.zeros(0)
    steps = np.array([s for s, _ in grasps])
    success = np.array([float(g) for _, g in grasps])
    cumulative = np.concatenate([[0.0], np.cumsum(success)])
    index = np.arange(1, len(success) + 1)
    start = np.maximum(index - window, 0)
    return steps, (cumulative[index] - cumulative[start]) / (index - start)


def plot_runs(log_dirs: Sequence[str], output: str, window: int = 200, labels: Sequence[str] | None = None,
              title: str = "Grasp success during training") -> str:
    """One PNG of rolling grasp success versus training step (action). Runs that share a label
    (the seeds of one method; by default the env id in each run's ``run.json``, else the folder
    name) are drawn as their mean with a shaded 95 % bootstrap band over runs, one colour per label."""
    from sb3_pushgrasp.experiments.figures import label_colour, pyplot

    plt = pyplot()
    groups: dict[str, list[str]] = {}
    for index, log_dir in enumerate(log_dirs):
        label = labels[index] if labels else run_label(log_dir)
        groups.setdefault(label, []).append(log_dir)
    figure, axis = plt.subplots(figsize=(7, 4), dpi=100)
    colours: dict[str, str] = {}
    for label, folders in groups.items():
        curves = [grasp_curve(read_actions(folder), window) for folder in folders]
        colour = label_colour(label, colours)
        if len(curves) == 1:
            _single_curve(axis, *curves[0], f"{label} (1 seed)" if labels else label, window, colour)
        else:
            _band(axis, curves, f"{label} ({len(curves)} seeds)", window, colour)
    axis.plot([], [], color="0.4", lw=0.8, ls=":", label=f"fewer than {window} attempts so far")
    axis.set_xlabel("training step (actions)")
    axis.set_ylabel(f"grasp success, last {window} attempts (%)")
    axis.set_ylim(0, 100)
    axis.grid(alpha=0.3)
    axis.set_title(title)
    axis.legend(loc="best", fontsize=8)  # where it covers the fewest points: curves start low or high
    figure.tight_layout()
    figure.savefig(output)
    plt.close(figure)
    return output


def run_label(log_dir: str) -> str:
    """The env id in the run folder's ``run.json``, else the folder's name."""
    from sb3_pushgrasp.experiments.train import read_run_file

    record = read_run_file(os.path.join(log_dir, "model.zip")) or {}
    return str(record.get("env_id", os.path.basename(os.path.normpath(log_dir))))


def _single_curve(axis: Any, steps: np.ndarray, rate: np.ndarray, label: str, window: int, colour: str) -> None:
    full = min(window - 1, len(steps))  # before this many attempts the window is not yet full
    axis.plot(steps[full:], 100 * rate[full:], color=colour, label=label)
    axis.plot(steps[:full + 1], 100 * rate[:full + 1], color=colour, lw=0.8, ls=":")


def _first_full_window_step(curves: list[tuple[np.ndarray, np.ndarray]], window: int) -> float:
    """The first training step at which every run's rolling window holds ``window`` attempts
    (a run with fewer attempts in all never fills it: its last step; 1 where no run has one)."""
    return max((float(steps[min(window, len(steps)) - 1]) for steps, _ in curves if len(steps)), default=1.0)


def _band(axis: Any, curves: list[tuple[np.ndarray, np.ndarray]], label: str, window: int, colour: str) -> None:
    from sb3_pushgrasp.experiments.stats import mean_curve_band

    last = max((int(steps[-1]) for steps, _ in curves if len(steps)), default=1)
    grid = np.linspace(1, last, min(last, 400))
    mean, low, high = mean_curve_band(curves, grid)
    dotted = int(np.searchsorted(grid, _first_full_window_step(curves, window)))  # windows not yet full
    axis.plot(grid[dotted:], 100 * mean[dotted:], color=colour, label=label)
    axis.plot(grid[:dotted + 1], 100 * mean[:dotted + 1], color=colour, lw=0.8, ls=":")
    axis.fill_between(grid, 100 * low, 100 * high, color=colour, alpha=0.25, lw=0)
