"""The files of a run's checkpoints: names, the newest, pruning old replay buffers, cutting CSV logs
back to a checkpoint, and the resume state beside each model (what it holds:
:mod:`sb3_pushgrasp.experiments.checkpoints`)."""

from __future__ import annotations

import os
import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["ResumeState", "buffer_path", "check_keep_buffers", "count_lines", "latest_checkpoint",
           "prune_replay_buffers", "read_state", "state_path", "truncate_lines", "write_state"]

CHECKPOINT_PATTERN = re.compile(r"^model_(\d+)_steps\.zip$")
BUFFER_PATTERN = re.compile(r"^model_replay_buffer_(\d+)_steps\.pkl$")
STATE_VERSION = 1


@dataclass
class ResumeState:
    """What a checkpoint needs beyond SB3's model and replay buffer (:mod:`~sb3_pushgrasp.experiments.checkpoints`)."""

    steps: int
    rng: dict[str, Any]
    metrics: dict[str, Any] | None
    monitor_lines: int
    episodes: list[dict[str, Any]]  # per env: {"start_state": ..., "actions": [int, ...]}
    version: int = STATE_VERSION


def buffer_path(checkpoint: Path, steps: int) -> Path:
    """The replay buffer beside ``model_<steps>_steps.zip`` (named as SB3's ``CheckpointCallback`` names it)."""
    return checkpoint.with_name(f"model_replay_buffer_{steps}_steps.pkl")


def state_path(checkpoint: Path, steps: int) -> Path:
    return checkpoint.with_name(f"state_{steps}_steps.pkl")


def latest_checkpoint(log_dir: str) -> tuple[int, Path] | None:
    """``(steps, path)`` of the newest ``checkpoints/model_<steps>_steps.zip``, or None."""
    folder = Path(log_dir) / "checkpoints"
    found = [(int(m.group(1)), p) for p in folder.glob("model_*_steps.zip") if (m := CHECKPOINT_PATTERN.match(p.name))]
    return max(found) if found else None


def check_keep_buffers(keep: int) -> None:
    if keep < 0:
        raise ValueError(f"keep_buffers must be >= 0 (0 keeps all), got {keep}")


def prune_replay_buffers(checkpoint_dir: str | os.PathLike, keep: int) -> list[Path]:
    """Delete all but the newest ``keep`` checkpointed replay buffers (``keep`` 0 deletes none); returns the deleted."""
    check_keep_buffers(keep)
    found = sorted((int(m.group(1)), p) for p in Path(checkpoint_dir).glob("model_replay_buffer_*_steps.pkl")
                   if (m := BUFFER_PATTERN.match(p.name)))
    doomed = [path for _, path in found[:-keep]] if keep else []
    for path in doomed:
        path.unlink()
    return doomed


def truncate_lines(path: str, keep: int) -> None:
    """Cut a text file back to its first ``keep`` lines (``monitor.csv`` back to a checkpoint)."""
    if not os.path.exists(path):
        return
    with open(path, encoding="utf-8") as handle:
        lines = handle.readlines()
    if len(lines) > keep:
        with open(path, "w", encoding="utf-8") as handle:
            handle.writelines(lines[:keep])


def count_lines(path: str) -> int:
    """Lines in a text file (0 where it does not exist)."""
    if not os.path.exists(path):
        return 0
    with open(path, encoding="utf-8") as handle:
        return sum(1 for _ in handle)


def write_state(checkpoint: Path, state: ResumeState) -> None:
    """Write the resume state beside ``checkpoint`` (``model_<steps>_steps.zip``)."""
    with open(state_path(checkpoint, state.steps), "wb") as handle:
        pickle.dump(state, handle)


def read_state(checkpoint: Path, steps: int) -> ResumeState | None:
    """The resume state saved with a checkpoint, or None for a checkpoint made before they existed."""
    path = state_path(checkpoint, steps)
    if not path.exists():
        return None
    try:
        with open(path, "rb") as handle:
            state = pickle.load(handle)
    except Exception as error:
        raise ValueError(f"resume state {str(path)!r} could not be read: {error}") from None
    if not isinstance(state, ResumeState) or state.version != STATE_VERSION:
        raise ValueError(f"resume state {str(path)!r} is not a version-{STATE_VERSION} ResumeState")
    return state
