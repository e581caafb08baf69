"""``sb3-pushgrasp train``: PushGraspDQN from a config entry, with metrics, checkpoints and resume.

A run folder holds ``run.json`` (env id and keyword arguments, the config used), ``actions.csv``
(one row per action, :class:`GraspMetricsCallback`), ``monitor.csv`` (SB3's episode log),
``checkpoints/`` (:mod:`~sb3_pushgrasp.experiments.checkpoints`: model, replay buffer and resume
state at every multiple of ``checkpoint_every`` steps, every ``checkpoint_minutes`` and on Ctrl-C;
only the newest ``keep_buffers`` buffers are kept) and ``model.zip``. Progress goes to standard
output as plain lines (:class:`~sb3_pushgrasp.callbacks.progress.ProgressCallback`).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from sb3_pushgrasp.experiments.checkpoint_files import (
    ResumeState,
    buffer_path,
    check_keep_buffers,
    latest_checkpoint,
    prune_replay_buffers,
    read_state,
    truncate_lines,
)
from sb3_pushgrasp.envs.registration import METHOD_ENV_ID
from sb3_pushgrasp.experiments.checkpoints import (
    RunCheckpoints,
    TrainingStopped,
    checkpoint_to_resume,
    remove_crash_leftovers,
    restore_run,
)
from sb3_pushgrasp.experiments.config import TrainConfig, default_config_path, import_callback, load_config
from sb3_pushgrasp.experiments.paths import portable_path
from sb3_pushgrasp.files import numbered_folder, read_json_object, write_text_atomically

__all__ = ["TrainResult", "latest_checkpoint", "make_env", "prune_replay_buffers", "resolve_profile", "train"]


@dataclass
class TrainResult:
    """Where a run left its files and how far it got."""

    log_dir: str
    model_path: str
    timesteps: int
    interrupted: bool


def resolve_profile(profile: str, device: str = "auto") -> str:
    """``auto``: the paper profile on CUDA, the fast one on CPU."""
    if profile not in ("paper", "fast", "auto"):
        raise ValueError(f"unknown profile {profile!r}; allowed: paper, fast, auto")
    if profile != "auto":
        return profile
    import torch

    on_cuda = device.startswith("cuda") or (device == "auto" and torch.cuda.is_available())
    return "paper" if on_cuda else "fast"


def make_env(env_id: str, env_kwargs: dict[str, Any], log_dir: str | None = None, seed: int | None = None,
             append_monitor: bool = False) -> gym.Env:
    """``gym.make`` an env id (registered on importing sb3_pushgrasp) with a Monitor; clear error for unknown ids."""
    from stable_baselines3.common.monitor import Monitor

    if env_id not in gym.registry:
        known = ", ".join(sorted(k for k in gym.registry if k.startswith(("PushGrasp", "GraspOnly"))))
        raise ValueError(f"unknown env id {env_id!r}; registered by sb3_pushgrasp: {known}")
    env = gym.make(env_id, **env_kwargs)
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    monitor_file = None if log_dir is None else os.path.join(log_dir, "monitor.csv")
    return Monitor(env, monitor_file, override_existing=not append_monitor,
                   info_keywords=_monitor_keywords(monitor_file if append_monitor else None))


MONITOR_KEYWORDS = ("objects_grasped", "num_objects", "scene")  # info keys monitor.csv records per episode


def _monitor_keywords(appended: str | None) -> tuple[str, ...]:
    """:data:`MONITOR_KEYWORDS`, or the columns of the ``monitor.csv`` a resumed run appends to
    (one begun before the ``scene`` column keeps its columns, so its rows stay aligned)."""
    if appended is None or not os.path.exists(appended):
        return MONITOR_KEYWORDS
    with open(appended, encoding="utf-8") as handle:
        handle.readline()  # Monitor's JSON comment
        header = handle.readline().strip().split(",")
    return tuple(key for key in MONITOR_KEYWORDS if key in header) if header != [""] else MONITOR_KEYWORDS


def _check_log_dir(log_dir: str) -> None:
    try:
        os.makedirs(log_dir, exist_ok=True)
    except OSError as error:
        raise ValueError(f"log dir {log_dir!r} cannot be created: {error}") from None
    if not os.access(log_dir, os.W_OK):
        raise ValueError(f"log dir {log_dir!r} is not writable")


def _callbacks(config: TrainConfig, log_dir: str, total: int, checkpoint_every: int, checkpoint_minutes: float,
               keep_buffers: int, progress_seconds: float | None, verbose: int) -> tuple[list[Any], Any, RunCheckpoints]:
    """The run's callbacks, in order: metrics, progress lines, checkpoints, the config's own."""
    from sb3_pushgrasp.callbacks import GraspMetricsCallback
    from sb3_pushgrasp.callbacks.progress import ProgressCallback

    metrics = GraspMetricsCallback(csv_path=os.path.join(log_dir, "actions.csv"), verbose=verbose)
    checkpoints = RunCheckpoints(log_dir, checkpoint_every, checkpoint_minutes * 60, keep_buffers, metrics, verbose)
    progress = [] if progress_seconds is None else [ProgressCallback(total, progress_seconds, metrics)]
    return [metrics, *progress, checkpoints, *(import_callback(path) for path in config.callbacks)], metrics, checkpoints


def _tensorboard_dir(log_dir: str) -> str | None:
    """``<log_dir>/tensorboard`` where TensorBoard is installed, else None."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return os.path.join(log_dir, "tensorboard")


def train(
    env_id: str = METHOD_ENV_ID,
    config_path: str | None = None,
    profile: str = "auto",
    timesteps: int | None = None,
    seed: int = 0,
    log_dir: str | None = None,
    device: str = "auto",
    resume: bool = False,
    checkpoint_every: int = 500,
    keep_buffers: int = 2,
    env_overrides: dict[str, Any] | None = None,
    policy_overrides: dict[str, Any] | None = None,
    algorithm_overrides: dict[str, Any] | None = None,
    progress_seconds: float | None = 30.0,
    verbose: int = 1,
    checkpoint_minutes: float = 10.0,
    env_process: bool = False,
) -> TrainResult:
    """Train PushGraspDQN on ``env_id`` with its config entry; see the module docstring for the files.

    :param timesteps: total actions of the run (default: the config's ``n_timesteps``).
    :param resume: continue from the newest checkpoint in ``log_dir`` exactly where it stopped
        (:mod:`~sb3_pushgrasp.experiments.checkpoints`); rows of ``actions.csv`` and ``monitor.csv``
        written after that checkpoint are dropped, so nothing is counted twice.
    :param checkpoint_every: a checkpoint at every multiple of this many steps.
    :param checkpoint_minutes: and one after this many minutes of wall-clock time since the last.
    :param keep_buffers: checkpointed replay buffers to keep, newest first (0 keeps all); with 2,
        the checkpoint before the newest can take over if the newest is damaged.
    :param progress_seconds: seconds between progress lines (None: none).
    :param env_overrides, policy_overrides, algorithm_overrides: keyword arguments that replace the
        config's (tests use them to shrink a run).
    :param env_process: step the env in a worker process, so each step overlaps the next batch's
        target values (the same run; 1.11x to 1.32x faster per step on a 2-core CPU whose other
        core is idle, slower where it is busy).
    """
    profile = resolve_profile(profile, device)
    path = config_path or str(default_config_path(profile))
    config = load_config(path, env_id)
    config.env_kwargs.update(env_overrides or {})
    config.policy_kwargs.update(policy_overrides or {})
    config.algorithm_kwargs.update(algorithm_overrides or {})
    total = int(timesteps if timesteps is not None else config.n_timesteps)
    check_keep_buffers(keep_buffers)
    if total < 1:
        raise ValueError(f"timesteps must be >= 1, got {total}")
    log_dir = log_dir or os.path.join("runs", f"{env_id}_{profile}_seed{seed}")
    _check_log_dir(log_dir)
    remove_crash_leftovers(log_dir)
    checkpoint = checkpoint_to_resume(log_dir) if resume else None
    if checkpoint is None:  # before the callbacks, the Monitor and the metrics log are made
        _set_aside_earlier_start(log_dir)
    callbacks, metrics, checkpoints = _callbacks(config, log_dir, total, checkpoint_every, checkpoint_minutes,
                                                 keep_buffers, progress_seconds, verbose)
    state = read_state(checkpoint[1], checkpoint[0]) if checkpoint is not None else None
    if state is not None:  # before the Monitor opens monitor.csv for appending
        truncate_lines(os.path.join(log_dir, "monitor.csv"), state.monitor_lines)
    env, model = _training_env(env_id, config.env_kwargs, log_dir, seed, checkpoint is not None, env_process), None
    try:
        model = _resume(checkpoint, state, env, device, log_dir, metrics, checkpoints) if checkpoint is not None else \
            _new_model(config, env, seed, device, verbose, log_dir)
        _write_run_file(log_dir, config, profile, path, seed, total)
        interrupted = _learn(model, total, callbacks, checkpoints, fresh=checkpoint is None)
    finally:  # every file the run holds open is closed, however it ended
        env.close()
        metrics.close()
        if getattr(model, "_logger", None) is not None:  # SB3 leaves its output files (TensorBoard's) open
            model.logger.close()
    final = os.path.join(log_dir, "model.zip")
    if not interrupted:
        model.save(final)
    return TrainResult(log_dir, final, model.num_timesteps, interrupted)


EARLIER_START_FILES = ("actions.csv", "monitor.csv", "run.json", "model.zip", "checkpoints")


def _set_aside_earlier_start(log_dir: str) -> None:
    """A run started from step 0 begins its own logs: what an earlier start left in the same folder
    (its ``actions.csv``, ``monitor.csv``, ``run.json``, ``model.zip`` and ``checkpoints/``: a run
    stopped before its first checkpoint, or one not resumed) moves into ``abandoned_<k>/`` (the first
    free ``k``), so it is kept, but never appended to, reported or resumed as this run's."""
    found = [name for name in EARLIER_START_FILES if os.path.exists(os.path.join(log_dir, name))]
    if not found:
        return
    target = str(numbered_folder(log_dir, "abandoned_"))
    for name in found:
        os.replace(os.path.join(log_dir, name), os.path.join(target, name))
    print(f"a new run from step 0: what an earlier start left in {log_dir!r} ({', '.join(found)}) is kept in "
          f"{target!r}", flush=True)


def _training_env(env_id: str, env_kwargs: dict[str, Any], log_dir: str, seed: int, append_monitor: bool,
                  env_process: bool) -> Any:
    """The run's env, checkpoint-ready (:class:`ResumableEnv` outermost), in a ``DummyVecEnv`` or,
    with ``env_process``, stepping in a ``SubprocVecEnv`` worker (PushGraspDQN then computes the
    next batch's targets while it steps)."""
    from functools import partial

    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    make = partial(_resumable_env, env_id, env_kwargs, log_dir, seed, append_monitor)
    return SubprocVecEnv([make]) if env_process else DummyVecEnv([make])


def _resumable_env(env_id: str, env_kwargs: dict[str, Any], log_dir: str, seed: int, append_monitor: bool) -> gym.Env:
    from sb3_pushgrasp.experiments.checkpoints import ResumableEnv

    return ResumableEnv(make_env(env_id, env_kwargs, log_dir, seed, append_monitor=append_monitor))


def _new_model(config: TrainConfig, env: Any, seed: int, device: str, verbose: int, log_dir: str) -> Any:
    from sb3_pushgrasp.dqn import PushGraspDQN

    return PushGraspDQN(config.policy, env, policy_kwargs=config.policy_kwargs, seed=seed, device=device,
                        verbose=verbose, tensorboard_log=_tensorboard_dir(log_dir), **config.algorithm_kwargs)


def _resume(checkpoint: tuple[int, Path], state: ResumeState | None, env: Any, device: str, log_dir: str,
            metrics: Any, checkpoints: RunCheckpoints) -> Any:
    """The checkpointed model with its replay buffer, the CSV cut back, the episode replayed."""
    from sb3_pushgrasp.buffers import CompactReplayBuffer
    from sb3_pushgrasp.callbacks.grasp_metrics import truncate_csv
    from sb3_pushgrasp.dqn import PushGraspDQN

    steps, model_path = checkpoint
    model = PushGraspDQN.load(model_path, env=env, device=device)
    saved_buffer = buffer_path(model_path, steps)
    if saved_buffer.exists():
        model.load_replay_buffer(saved_buffer)
        if not isinstance(model.replay_buffer, CompactReplayBuffer):  # a checkpoint from before it existed
            model.replay_buffer = CompactReplayBuffer.from_buffer(model.replay_buffer)
    else:
        print(f"warning: {saved_buffer} is missing (pruned by --keep-buffers?): the replay buffer starts empty",
              flush=True)
    truncate_csv(os.path.join(log_dir, "actions.csv"), steps)
    if state is None:
        model._last_obs = None  # no saved random state: start from a fresh scene
        print(f"resumed from step {steps} ({model_path}); it has no saved random state, so a fresh scene follows",
              flush=True)
        return model
    episode_actions = sum(len(e["actions"]) for e in state.episodes)
    restore_run(model, state, metrics, checkpoints)
    print(f"resumed from step {steps} ({model_path}): replayed the current episode's {episode_actions} action(s), "
          "random state restored", flush=True)
    return model


def _learn(model: Any, total: int, callbacks: list[Any], checkpoints: RunCheckpoints, fresh: bool) -> bool:
    """``model.learn`` up to ``total`` steps; Ctrl-C saves a checkpoint between two actions and
    stops (a second Ctrl-C stops at once). Returns whether the run was interrupted."""
    remaining = total - model.num_timesteps
    if remaining <= 0:
        return False
    with _stop_on_ctrl_c(checkpoints):
        try:
            model.learn(remaining, callback=callbacks, reset_num_timesteps=fresh, progress_bar=False)
        except TrainingStopped as stopped:
            print(f"interrupted: {stopped}; the same command with --resume goes on from there", flush=True)
            return True
        except KeyboardInterrupt:
            checkpoints.writer.wait()  # a checkpoint being written is finished first
            last = latest_checkpoint(checkpoints.log_dir)
            since = "the start" if last is None else f"step {last[0]}"
            print(f"stopped at once at step {model.num_timesteps}; --resume goes on from the last checkpoint ({since})",
                  flush=True)
            return True
    return False


@contextlib.contextmanager
def _stop_on_ctrl_c(checkpoints: RunCheckpoints) -> Iterator[None]:
    """The first SIGINT asks for a checkpoint and a stop after the current action; the next one
    interrupts at once. Only in the main thread (where Python delivers signals)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def ask_to_stop(signum: int, frame: Any) -> None:
        checkpoints.stop_requested = True
        signal.signal(signal.SIGINT, previous)
        print("\nCtrl-C: saving a checkpoint after this action, then stopping (Ctrl-C again stops at once)", flush=True)

    previous = signal.signal(signal.SIGINT, ask_to_stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _write_run_file(log_dir: str, config: TrainConfig, profile: str, path: str, seed: int, total: int) -> None:
    """``run.json``: the run's settings and the code that trained it (``code``: the commit it
    started at; ``resumed_with``: the commits of resumes under other code). Only a resume finds one
    there: a run from step 0 has moved an earlier start's aside (:func:`_set_aside_earlier_start`)."""
    record = {"env_id": config.env_id, "profile": profile, "config": portable_path(path), "seed": seed,
              "timesteps": total, **{k: v for k, v in asdict(config).items() if k != "env_id"}}
    run_file, now = os.path.join(log_dir, "run.json"), code_version()
    earlier = _earlier_run_file(run_file)
    record["code"] = earlier.get("code", now) if earlier else now
    resumed = list(earlier.get("resumed_with", [])) if earlier else []
    if now != record["code"] and now not in resumed:
        resumed.append(now)
    if resumed:
        record["resumed_with"] = resumed
    write_text_atomically(run_file, json.dumps(record, indent=2, default=str))


def _earlier_run_file(run_file: str) -> dict[str, Any] | None:
    """A resumed run's ``run.json`` (None where there is none); one that cannot be read is renamed
    ``run.json.damaged`` and the run goes on with a new one (its settings come from the config)."""
    if not os.path.exists(run_file):
        return None
    try:
        return read_json_object(run_file)
    except ValueError as error:
        os.replace(run_file, run_file + ".damaged")
        print(f"warning: {error}; kept as run.json.damaged, a new run.json names this start's code", flush=True)
        return None


def code_version() -> dict[str, Any]:
    """``{"commit": ..., "dirty": ...}`` of the git checkout this package runs from, or the
    package version where it is not one (an installed wheel)."""
    import subprocess

    from sb3_pushgrasp import __version__

    folder = os.path.dirname(os.path.abspath(__file__))
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=folder, capture_output=True, text=True, timeout=10)
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=folder,
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {"version": __version__}
    if commit.returncode != 0:
        return {"version": __version__}
    return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip()), "version": __version__}


def read_run_file(model_path: str) -> dict[str, Any] | None:
    """The ``run.json`` beside a model (or its run folder, for checkpoints), or None; ``ValueError``
    naming it where it is not a JSON object."""
    folder = Path(model_path).resolve().parent
    for candidate in (folder / "run.json", folder.parent / "run.json"):
        if candidate.exists():
            return read_json_object(str(candidate))
    return None
