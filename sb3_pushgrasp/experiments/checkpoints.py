"""Checkpoints a run can be trusted to resume from, exactly.

A checkpoint is taken between two actions, where SB3 starts collecting the next one (the last
action stored, its gradient step done): ``checkpoints/model_<N>_steps.zip`` (the model),
``model_replay_buffer_<N>_steps.pkl`` (the replay buffer) and ``state_<N>_steps.pkl``: every
random generator the run draws from (NumPy's global one, Python's, torch's, the env's and the
action space's), the metrics callback's counts, the line count of ``monitor.csv`` and, per env,
the random state its current episode's scene was drawn from with the actions taken since.

Resuming rebuilds that episode by replaying those actions from the same scene (the simulator is
deterministic), then restores the generators, so the run goes on as if it had not stopped: the
same scenes, the same actions, the same rows in ``actions.csv``.

The env state is read and set through the VecEnv (``env_method``, ``get_attr``) on a
:class:`ResumableEnv`, the outermost wrapper ``train`` gives each env, so the env may step in
this process or in a ``SubprocVecEnv`` worker.

Checkpoints come at absolute multiples of ``every_steps`` (step 500, 1000, ... however often the
run was resumed), after ``every_seconds`` of wall-clock time since the last one, and when a
Ctrl-C asks the run to stop.
"""

from __future__ import annotations

import copy
import io
import os
import pickle
import random
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from sb3_pushgrasp.experiments.checkpoint_files import (
    CheckpointError,
    ResumeState,
    check_checkpoints,
    count_lines,
    prune_replay_buffers,
    set_aside_after,
    write_checkpoint_files,
)
from sb3_pushgrasp.files import fsync_file, remove_partial_files

__all__ = ["BackgroundWriter", "ResumableEnv", "RunCheckpoints", "TrainingStopped", "capture_rng", "checkpoint_contents",
           "checkpoint_path", "checkpoint_to_resume", "remove_crash_leftovers", "restore_rng", "restore_run",
           "save_checkpoint", "write_checkpoint"]

class TrainingStopped(Exception):
    """Raised between two actions once a stop was asked for and the checkpoint is saved."""

    def __init__(self, steps: int, path: Path) -> None:
        super().__init__(f"stopped at step {steps}: saved {path}")
        self.steps, self.path = steps, path


# -- random state -------------------------------------------------------------------------------
class ResumableEnv(gym.Wrapper):
    """The outermost wrapper of a training env: what checkpoints read and set, reached through a
    VecEnv's ``env_method`` and ``get_attr``, so the env may run in this process
    (``DummyVecEnv``) or in a worker (``SubprocVecEnv``)."""

    def rng_states(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The env's ``np_random`` state and its action space's."""
        return (copy.deepcopy(self.unwrapped.np_random.bit_generator.state),
                copy.deepcopy(self.action_space.np_random.bit_generator.state))

    def set_rng_states(self, env_state: dict[str, Any], space_state: dict[str, Any]) -> None:
        """Put back what :meth:`rng_states` gave."""
        self.unwrapped.np_random.bit_generator.state = env_state
        self.action_space.np_random.bit_generator.state = space_state

    def replay_episode(self, start_state: dict[str, Any] | None, actions: list[int]) -> dict[str, np.ndarray]:
        """:func:`replay_episode` on this env, through every wrapper (the Monitor sees the steps)."""
        return replay_episode(self, start_state, actions)


def _vec_env(model: Any) -> Any:
    """The model's VecEnv, whose envs must be :class:`ResumableEnv` (``train`` wraps them)."""
    venv = model.get_env()
    if venv is None:
        raise ValueError("the model has no env: checkpoints need the training env")
    return venv


def _start_states(model: Any, indices: list[int] | None = None) -> list[dict[str, Any] | None]:
    """Each env's ``episode_start_state`` (the generator state its current scene was drawn from)."""
    return list(_vec_env(model).get_attr("episode_start_state", indices))


def capture_rng(model: Any) -> dict[str, Any]:
    """Every generator a run draws from: global NumPy, Python, torch (and CUDA), each env's
    ``np_random`` and action space, and the model's action space."""
    envs = _vec_env(model).env_method("rng_states")
    return {
        "numpy": np.random.get_state(),
        "python": random.getstate(),
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None,
        "env": [env_state for env_state, _ in envs],
        "env_action_space": [space_state for _, space_state in envs],
        "action_space": model.action_space.np_random.bit_generator.state,
    }


def restore_rng(model: Any, rng: dict[str, Any]) -> None:
    """Put back what :func:`capture_rng` took."""
    np.random.set_state(rng["numpy"])
    random.setstate(rng["python"])
    torch.set_rng_state(rng["torch"])
    if rng["cuda"] is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(rng["cuda"])
    venv = _vec_env(model)
    if venv.num_envs != len(rng["env"]):
        raise ValueError(f"the checkpoint has {len(rng['env'])} env(s), the run {venv.num_envs}")
    for index, (env_state, space_state) in enumerate(zip(rng["env"], rng["env_action_space"], strict=True)):
        venv.env_method("set_rng_states", env_state, space_state, indices=[index])
    model.action_space.np_random.bit_generator.state = rng["action_space"]


# -- saving -----------------------------------------------------------------------------------------
def checkpoint_contents(model: Any, state: ResumeState) -> dict[str, bytes]:
    """The checkpoint's files as bytes, serialised now (between two actions): SB3's model zip, its
    replay buffer pickle, the resume state pickle."""
    from stable_baselines3.common.save_util import save_to_pkl

    model_bytes, buffer_bytes = io.BytesIO(), io.BytesIO()
    model.save(model_bytes)
    save_to_pkl(buffer_bytes, model.replay_buffer)
    return {"model": model_bytes.getvalue(), "replay_buffer": buffer_bytes.getvalue(),
            "state": pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)}


def checkpoint_path(log_dir: str, steps: int) -> Path:
    return Path(log_dir) / "checkpoints" / f"model_{steps}_steps.zip"


def write_checkpoint(log_dir: str, steps: int, contents: dict[str, bytes], keep_buffers: int) -> None:
    """Flush the logs' rows to disk, write the checkpoint whole or not at all
    (:func:`~sb3_pushgrasp.experiments.checkpoint_files.write_checkpoint_files`), then prune older
    replay buffers. :raises CheckpointError: where it cannot be written (a full disk)."""
    for log in ("actions.csv", "monitor.csv"):  # a resume after a power cut finds every row up to it
        if os.path.exists(os.path.join(log_dir, log)):
            fsync_file(os.path.join(log_dir, log))
    path = checkpoint_path(log_dir, steps)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_checkpoint_files(path, steps, contents)
    prune_replay_buffers(path.parent, keep_buffers)


def save_checkpoint(model: Any, log_dir: str, keep_buffers: int, state: ResumeState) -> Path:
    """Write a checkpoint of ``model.num_timesteps`` now (:func:`write_checkpoint`); returns the model's path."""
    write_checkpoint(log_dir, model.num_timesteps, checkpoint_contents(model, state), keep_buffers)
    return checkpoint_path(log_dir, model.num_timesteps)


class BackgroundWriter:
    """One checkpoint write at a time on a thread, while training goes on (file writes, ``fsync``
    and hashing release the GIL); its error is raised in the training thread at the next
    :meth:`check`, :meth:`submit` or :meth:`wait`."""

    def __init__(self) -> None:
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None

    def submit(self, write: Any, *args: Any) -> None:
        """Run ``write(*args)`` once the previous write is done."""
        self.wait()

        def run() -> None:
            try:
                write(*args)
            except BaseException as error:  # handed to the training thread
                self._error = error

        self._thread = threading.Thread(target=run, name="checkpoint-writer")  # not daemon: a write finishes
        self._thread.start()

    def check(self) -> None:
        """Raise the last write's error, if it failed."""
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def wait(self) -> None:
        """Wait for the write in progress, then :meth:`check`."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.check()


@dataclass
class _Episode:
    start_state: dict[str, Any] | None
    actions: list[int] = field(default_factory=list)


class RunCheckpoints(BaseCallback):
    """Checkpoints between two actions (module docstring): at absolute multiples of
    ``every_steps``, after ``every_seconds`` since the last one, and when :attr:`stop_requested`
    is set (then :class:`TrainingStopped` is raised after saving). Each is serialised between the
    two actions and written by a :class:`BackgroundWriter` while training goes on; training ends
    (or stops) only once the last one is on disk, and a failed write stops it at the next step.

    :param metrics: the run's :class:`~sb3_pushgrasp.callbacks.GraspMetricsCallback`, whose counts are saved.
    """

    def __init__(self, log_dir: str, every_steps: int, every_seconds: float, keep_buffers: int,
                 metrics: Any = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        if every_steps < 1:
            raise ValueError(f"checkpoint_every must be >= 1 step, got {every_steps}")
        if not every_seconds > 0:
            raise ValueError(f"checkpoint interval must be > 0 seconds, got {every_seconds}")
        self.log_dir, self.every_steps, self.every_seconds = log_dir, every_steps, every_seconds
        self.keep_buffers, self.metrics = keep_buffers, metrics
        self.stop_requested = False
        self.episodes: list[_Episode] = []
        self._saved_at = -1
        self._saved_time = time.monotonic()
        self.writer = BackgroundWriter()

    def continue_episodes(self, episodes: list[dict[str, Any]]) -> None:
        """Go on recording the episodes a resumed run replayed."""
        self.episodes = [_Episode(e["start_state"], list(e["actions"])) for e in episodes]

    def _on_training_start(self) -> None:
        self._saved_at, self._saved_time = self.num_timesteps, time.monotonic()
        if not self.episodes:
            self.episodes = [_Episode(state) for state in _start_states(self.model)]

    def _on_step(self) -> bool:
        actions = np.asarray(self.locals["actions"]).reshape(-1)
        dones = np.asarray(self.locals["dones"]).reshape(-1)
        for index, episode in enumerate(self.episodes):
            if dones[index]:  # the vec env has reset it: a new episode from a new scene
                self.episodes[index] = _Episode(_start_states(self.model, [index])[0])
            else:
                episode.actions.append(int(actions[index]))
        self.writer.check()  # a checkpoint that could not be written (a full disk) stops the run here
        return True

    def _due(self) -> bool:
        if self.num_timesteps == self._saved_at:
            return False
        return (self.stop_requested or self.num_timesteps % self.every_steps == 0
                or time.monotonic() - self._saved_time >= self.every_seconds)

    def _on_rollout_start(self) -> None:
        if not self._due():
            return
        path = self.save()
        if self.stop_requested:
            self.writer.wait()
            raise TrainingStopped(self.num_timesteps, path)

    def _on_training_end(self) -> None:
        if self.num_timesteps % self.every_steps == 0 and self.num_timesteps != self._saved_at:
            self.save()
        self.writer.wait()

    def save(self) -> Path:
        """Checkpoint the run as it is now (call between two actions): serialised here, written in
        the background (:func:`write_checkpoint`); returns the model's path."""
        state = ResumeState(
            steps=self.num_timesteps,
            rng=capture_rng(self.model),
            metrics=self.metrics.state_dict() if self.metrics is not None else None,
            monitor_lines=count_lines(os.path.join(self.log_dir, "monitor.csv")),
            episodes=[{"start_state": e.start_state, "actions": list(e.actions)} for e in self.episodes],
        )
        contents = checkpoint_contents(self.model, state)
        self.writer.submit(write_checkpoint, self.log_dir, self.num_timesteps, contents, self.keep_buffers)
        self._saved_at, self._saved_time = self.num_timesteps, time.monotonic()
        path = checkpoint_path(self.log_dir, self.num_timesteps)
        if self.verbose:
            print(f"checkpoint at step {self.num_timesteps}: {path}", flush=True)
        return path


# -- resuming ---------------------------------------------------------------------------------------
def remove_crash_leftovers(log_dir: str) -> None:
    """Delete the ``*.partial`` files a crash left mid-write (nothing reads them; the files they
    were to replace are whole)."""
    removed = remove_partial_files(log_dir) + remove_partial_files(os.path.join(log_dir, "checkpoints"))
    if removed:
        print(f"removed {len(removed)} unfinished file(s) a crash left mid-write: "
              f"{', '.join(p.name for p in removed)}", flush=True)


def checkpoint_to_resume(log_dir: str) -> tuple[int, Path]:
    """The newest complete checkpoint; says why each newer one is skipped and sets those aside.

    :raises CheckpointError: where none is complete, naming each file and what to do."""
    skipped, chosen = [], None
    for check in check_checkpoints(log_dir):  # newest first, up to the first complete one
        if check.problem is None:
            chosen = check
            break
        skipped.append(check)
    if chosen is None:
        found = "; ".join(f"step {c.steps}: {c.problem}" for c in skipped) or "it holds none"
        raise CheckpointError(f"--resume: no complete checkpoint in {os.path.join(log_dir, 'checkpoints')!r} ({found}). "
                              "Put back the damaged file from a copy, or train again without --resume (what the "
                              "folder holds is then kept in abandoned_<k>/)")
    for check in skipped:
        print(f"skipping the checkpoint of step {check.steps}: {check.problem}", flush=True)
    aside = set_aside_after(log_dir, chosen.steps)
    if aside is not None:
        print(f"the skipped checkpoints' files are kept in {str(aside)!r}; resuming from step {chosen.steps}", flush=True)
    return chosen.steps, chosen.model

def replay_episode(env: Any, start_state: dict[str, Any] | None, actions: list[int]) -> dict[str, np.ndarray]:
    """Rebuild an episode: its scene from ``start_state``, then ``actions``; the last observation."""
    if start_state is not None:
        env.unwrapped.np_random.bit_generator.state = start_state
    obs, _ = env.reset()
    for action in actions:
        obs, *_ = env.step(action)
    return obs


def restore_run(model: Any, state: ResumeState, metrics: Any, checkpoints: RunCheckpoints) -> None:
    """Replay each env's current episode, then put back the generators and the callbacks' counts."""
    venv = _vec_env(model)
    if venv.num_envs != len(state.episodes):
        raise ValueError(f"the checkpoint has {len(state.episodes)} env(s), the run {venv.num_envs}")
    observations = [venv.env_method("replay_episode", e["start_state"], e["actions"], indices=[index])[0]
                    for index, e in enumerate(state.episodes)]
    model._last_obs = {key: np.stack([o[key] for o in observations]) for key in observations[0]}
    model._last_original_obs = model._last_obs
    model._last_episode_starts = np.array([not e["actions"] for e in state.episodes])
    restore_rng(model, state.rng)
    if metrics is not None and state.metrics is not None:
        metrics.load_state_dict(state.metrics)
    checkpoints.continue_episodes(state.episodes)
