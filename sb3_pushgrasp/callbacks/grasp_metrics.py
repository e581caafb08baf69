"""GraspMetricsCallback: grasp success per group of 100 grasped objects, episode metrics, a CSV log.

Reads only ``infos``, ``rewards`` and ``dones`` of each step (docs/design.md §5, §9), for any number of envs.
"""

from __future__ import annotations

import csv
import io
import os
from collections import deque
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_pushgrasp.files import write_text_atomically

__all__ = ["CSV_COLUMNS", "GraspMetricsCallback", "episode_scores", "truncate_csv"]

CSV_COLUMNS = ("step", "episode", "env", "primitive", "rotation", "pixel_row", "pixel_col", "reward", "grasp_success",
               "change_ratio", "objects_remaining")


@dataclass
class _Episode:
    """Running counts of one env's current episode."""

    index: int
    actions: int = 0
    pushes: int = 0
    grasps: int = 0
    successes: int = 0
    reward: float = 0.0


@dataclass
class _Group:
    """The current group: grasp attempts and successes until ``group_size`` objects are grasped."""

    attempts: int = 0
    successes: int = 0
    closed: list[float] = field(default_factory=list)


def truncate_csv(path: str, last_step: int) -> int:
    """Keep the rows up to ``step == last_step`` (work done after a checkpoint goes), replacing the
    file atomically; a row a crash cut short ends what is kept. Returns the rows kept."""
    if not os.path.exists(path):
        return 0
    with open(path, newline="", encoding="utf-8") as handle:
        text = handle.read()
    lines = text.splitlines(keepends=True)
    kept: list[list[str]] = []
    for row, line in zip(csv.reader(lines[1:]), lines[1:], strict=False):
        if not line.endswith("\n") or len(row) != len(CSV_COLUMNS) or not row[0].isdigit() or int(row[0]) > last_step:
            break
        kept.append(row)
    out = io.StringIO(newline="")
    writer = csv.writer(out)
    writer.writerow(CSV_COLUMNS)
    writer.writerows(kept)
    write_text_atomically(path, out.getvalue())
    return len(kept)


def episode_scores(placed: int, grasped: int, actions: int) -> dict[str, float]:
    """An episode's ``completion`` (1.0 when every placed object was grasped) and ``action_efficiency``
    (objects grasped per action), as docs/design.md §9 defines them; both 0.0 where there was nothing to do."""
    return {"completion": float(placed > 0 and grasped >= placed),
            "action_efficiency": grasped / actions if actions else 0.0}


class GraspMetricsCallback(BaseCallback):
    """Log grasp metrics through SB3's logger and, optionally, one CSV row per action.

    Logged keys: ``grasp/group_success`` (success inside each closed group of ``group_size``
    grasped objects, the paper's training group), ``grasp/rolling_success`` (last
    ``rolling_window`` attempts), and per finished episode ``episode/pushes``, ``episode/grasps``,
    ``episode/completion`` (every placed object grasped), ``episode/action_efficiency`` (objects
    grasped / actions) and ``episode/reward``.

    :param group_size: grasped objects per group.
    :param rolling_window: grasp attempts in the rolling success rate.
    :param csv_path: file for the per-action CSV; appended to when it exists (resumed runs).
    """

    def __init__(self, group_size: int = 100, rolling_window: int = 200, csv_path: str | None = None,
                 verbose: int = 0) -> None:
        super().__init__(verbose)
        if group_size < 1 or rolling_window < 1:
            raise ValueError(f"group_size and rolling_window must be >= 1, got {group_size} and {rolling_window}")
        self.group_size = group_size
        self.rolling_window = rolling_window
        self.csv_path = csv_path
        self.group = _Group()
        self.recent: deque[bool] = deque(maxlen=rolling_window)
        self.episodes: list[_Episode] = []
        self.finished: list[dict[str, float]] = []
        self._next_episode = 0
        self._restored = False
        self._handle: Any = None
        self._writer: Any = None

    # -- resume ---------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything the callback counts (groups, rolling window, open episodes), for a checkpoint."""
        return {"group": asdict(self.group), "recent": list(self.recent), "episodes": [asdict(e) for e in self.episodes],
                "finished": list(self.finished), "next_episode": self._next_episode}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Go on from :meth:`state_dict`'s counts: a resumed run logs what an uninterrupted one would."""
        self.group = _Group(**state["group"])
        self.recent = deque(state["recent"], maxlen=self.rolling_window)
        self.episodes = [_Episode(**e) for e in state["episodes"]]
        self.finished = list(state["finished"])
        self._next_episode = int(state["next_episode"])
        self._restored = True

    # -- lifetime -------------------------------------------------------------------------------
    def _on_training_start(self) -> None:
        if self.csv_path is not None and self._handle is None:
            self._open_csv(self.csv_path)

    def _open_csv(self, path: str) -> None:
        folder = os.path.dirname(os.path.abspath(path))
        os.makedirs(folder, exist_ok=True)
        existing = os.path.exists(path) and os.path.getsize(path) > 0
        if existing and not self._restored:  # without saved counts, episodes go on after the file's
            with open(path, newline="", encoding="utf-8") as handle:
                episodes = [int(row["episode"]) for row in csv.DictReader(handle)]
            self._next_episode = max(episodes, default=-1) + 1
        self._handle = open(path, "a", newline="", encoding="utf-8")  # open for the whole run
        self._writer = csv.writer(self._handle)
        if not existing:
            self._writer.writerow(CSV_COLUMNS)
            self._handle.flush()

    def _on_training_end(self) -> None:
        self.close()

    def close(self) -> None:
        """Close the CSV log (training's end does; a run that failed calls it itself)."""
        if self._handle is not None:
            self._handle.close()
            self._handle = self._writer = None

    # -- per step -------------------------------------------------------------------------------
    def _episode(self, env_index: int) -> _Episode:
        while len(self.episodes) <= env_index:
            self.episodes.append(_Episode(self._next_episode))
            self._next_episode += 1
        return self.episodes[env_index]

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        # float32 as SB3's DummyVecEnv holds them (a SubprocVecEnv hands on the env's float64): the
        # same numbers in the log wherever the env runs, and the ones the replay buffer stores.
        rewards = np.asarray(self.locals["rewards"], dtype=np.float32).reshape(-1)
        dones = np.asarray(self.locals["dones"]).reshape(-1)
        for env_index, info in enumerate(infos):
            if "primitive" in info:
                self.record(env_index, info, float(rewards[env_index]))
            if dones[env_index]:
                self.end_episode(env_index, info)
        if self.recent:
            self.logger.record("grasp/rolling_success", float(np.mean(self.recent)))
        return True

    def record(self, env_index: int, info: dict[str, Any], reward: float) -> None:
        """Account one action of env ``env_index``."""
        episode = self._episode(env_index)
        episode.actions += 1
        episode.reward += reward
        if info["primitive"] == "push":
            episode.pushes += 1
        else:
            success = bool(info["grasp_success"])
            episode.grasps += 1
            episode.successes += int(success)
            self.recent.append(success)
            self.group.attempts += 1
            self.group.successes += int(success)
            if self.group.successes == self.group_size:
                self._close_group()
        if self._writer is not None:
            row, col = info["pixel"]
            self._writer.writerow([self.num_timesteps, episode.index, env_index, info["primitive"], info["rotation"], row,
                                   col, reward, info["grasp_success"], info["change_ratio"], info["objects_remaining"]])
            self._handle.flush()

    def _close_group(self) -> None:
        rate = self.group.successes / self.group.attempts
        self.group.closed.append(rate)
        self.logger.record("grasp/group_success", rate)
        self.logger.record("grasp/groups", len(self.group.closed))
        if self.verbose:
            print(f"group {len(self.group.closed)}: {self.group_size} objects in {self.group.attempts} grasps ({rate:.1%})")
        self.group.attempts = self.group.successes = 0

    def end_episode(self, env_index: int, info: dict[str, Any]) -> None:
        """Close env ``env_index``'s episode, log its metrics and start the next one."""
        episode = self._episode(env_index)
        grasped = int(info.get("objects_grasped", episode.successes))
        placed = int(info.get("num_objects", grasped))
        metrics = {
            "pushes": episode.pushes,
            "grasps": episode.grasps,
            **episode_scores(placed, grasped, episode.actions),
            "reward": episode.reward,
        }
        self.finished.append(metrics)
        for key, value in metrics.items():
            self.logger.record_mean(f"episode/{key}", value)
        self.episodes[env_index] = _Episode(self._next_episode)
        self._next_episode += 1

    @property
    def group_success(self) -> list[float]:
        """Grasp success of every closed group, in order."""
        return list(self.group.closed)
