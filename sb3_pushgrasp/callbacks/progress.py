"""ProgressCallback: plain progress lines (steps, rate, ETA, rolling grasp success) that read the
same in a terminal and in a log file."""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["ProgressCallback", "format_duration"]


def format_duration(seconds: float) -> str:
    """``3h05m``, ``4m12s`` or ``37s``."""
    seconds = max(0, round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}h{minutes:02d}m"
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


class ProgressCallback(BaseCallback):
    """Print a line every ``every_seconds`` (and at the first and the last step):
    ``step 120/3000 (4.0%) | 0.52 actions/s | ETA 1h32m | rolling grasp success 45% (last 200) | episode 12``.

    The rate counts the actions of this process only (a resumed run does not inherit the old
    rate). SB3's progress bar needs a terminal and shows ``0 it/s`` below one action per second.

    :param total: the run's total steps (a resumed run's too).
    :param metrics: a :class:`~sb3_pushgrasp.callbacks.GraspMetricsCallback` for the rolling success and episodes.
    :param stream: where the lines go (default: standard output, flushed per line).
    """

    def __init__(self, total: int, every_seconds: float = 30.0, metrics: Any = None, stream: TextIO | None = None) -> None:
        super().__init__(0)
        if not every_seconds > 0:
            raise ValueError(f"progress interval must be > 0 seconds, got {every_seconds}")
        self.total, self.every_seconds, self.metrics = total, every_seconds, metrics
        self.stream = stream
        self._start_step = 0
        self._start_time = self._printed_time = 0.0

    def _on_training_start(self) -> None:
        self._start_step = self.num_timesteps
        self._start_time = self._printed_time = time.monotonic()

    def _on_step(self) -> bool:
        now = time.monotonic()
        first = self.num_timesteps == self._start_step + 1
        if first or self.num_timesteps >= self.total or now - self._printed_time >= self.every_seconds:
            self._printed_time = now
            print(self.line(now), file=self.stream or sys.stdout, flush=True)
        return True

    def line(self, now: float | None = None) -> str:
        """The progress line as of ``now`` (``time.monotonic()``)."""
        now = time.monotonic() if now is None else now
        done, elapsed = self.num_timesteps - self._start_step, max(now - self._start_time, 1e-9)
        rate = done / elapsed
        parts = [f"step {self.num_timesteps}/{self.total} ({self.num_timesteps / max(self.total, 1):.1%})",
                 f"{rate:.2f} actions/s" if rate >= 0.1 else f"{1 / rate if rate else float('inf'):.1f} s/action"]
        left = self.total - self.num_timesteps
        parts.append(f"ETA {format_duration(left / rate)}" if rate > 0 and left > 0 else f"elapsed {format_duration(elapsed)}")
        if self.metrics is not None:
            recent = self.metrics.recent
            if recent:
                parts.append(f"rolling grasp success {np.mean(recent):.0%} (last {len(recent)})")
            parts.append(f"episode {self.metrics.episodes[0].index if self.metrics.episodes else 0}")
        return " | ".join(parts)
