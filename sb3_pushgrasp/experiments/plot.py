"""``sb3-pushgrasp plot``: training curves (rolling grasp success versus action) from ``actions.csv`` logs."""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence

import numpy as np

__all__ = ["grasp_curve", "plot_runs", "read_actions"]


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
    """One PNG with each run's rolling grasp success versus training step (action)."""
    from sb3_pushgrasp.experiments.figures import pyplot

    plt = pyplot()
    figure, axis = plt.subplots(figsize=(7, 4), dpi=100)
    for index, log_dir in enumerate(log_dirs):
        steps, rate = grasp_curve(read_actions(log_dir), window)
        label = labels[index] if labels else os.path.basename(os.path.normpath(log_dir))
        full = min(window - 1, len(steps))  # before this many attempts the window is not yet full
        line, = axis.plot(steps[full:], 100 * rate[full:], label=label)
        axis.plot(steps[:full + 1], 100 * rate[:full + 1], color=line.get_color(), lw=0.8, ls=":")
    axis.plot([], [], color="0.4", lw=0.8, ls=":", label=f"fewer than {window} attempts so far")
    axis.set_xlabel("training step (actions)")
    axis.set_ylabel(f"grasp success, last {window} attempts (%)")
    axis.set_ylim(0, 100)
    axis.grid(alpha=0.3)
    axis.set_title(title)
    axis.legend(loc="lower right")
    figure.tight_layout()
    figure.savefig(output)
    plt.close(figure)
    return output
