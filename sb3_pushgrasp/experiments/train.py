"""``sb3-pushgrasp train``: PushGraspDQN from a config entry, with metrics, checkpoints and resume.

A run folder holds ``run.json`` (env id and keyword arguments, the config used), ``actions.csv``
(one row per action, :class:`GraspMetricsCallback`), ``monitor.csv`` (SB3's episode log),
``checkpoints/`` (the model every ``checkpoint_every`` steps, with its replay buffer; only the newest
``keep_buffers`` buffers are kept, since one is about 500 MB at 112^2 and resuming needs only the
newest) and ``model.zip``.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.callbacks import CheckpointCallback

from sb3_pushgrasp.experiments.config import TrainConfig, default_config_path, import_callback, load_config

__all__ = ["TrainResult", "latest_checkpoint", "make_env", "prune_replay_buffers", "resolve_profile", "train"]

CHECKPOINT_PATTERN = re.compile(r"^model_(\d+)_steps\.zip$")
BUFFER_PATTERN = re.compile(r"^model_replay_buffer_(\d+)_steps\.pkl$")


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
    import sb3_pushgrasp  # noqa: F401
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
                   info_keywords=("objects_grasped", "num_objects"))


def latest_checkpoint(log_dir: str) -> tuple[int, Path] | None:
    """``(steps, path)`` of the newest ``checkpoints/model_<steps>_steps.zip``, or None."""
    folder = Path(log_dir) / "checkpoints"
    found = [(int(m.group(1)), p) for p in folder.glob("model_*_steps.zip") if (m := CHECKPOINT_PATTERN.match(p.name))]
    return max(found) if found else None


def _buffer_path(checkpoint: Path, steps: int) -> Path:
    """The replay buffer saved beside ``checkpoints/model_<steps>_steps.zip``, named as SB3's ``CheckpointCallback`` does."""
    return checkpoint.with_name(f"model_replay_buffer_{steps}_steps.pkl")


def _check_keep_buffers(keep: int) -> None:
    if keep < 0:
        raise ValueError(f"keep_buffers must be >= 0 (0 keeps all), got {keep}")


def prune_replay_buffers(checkpoint_dir: str | os.PathLike, keep: int) -> list[Path]:
    """Delete all but the newest ``keep`` checkpointed replay buffers (``keep`` 0 deletes none); returns the deleted."""
    _check_keep_buffers(keep)
    found = sorted((int(m.group(1)), p) for p in Path(checkpoint_dir).glob("model_replay_buffer_*_steps.pkl")
                   if (m := BUFFER_PATTERN.match(p.name)))
    doomed = [path for _, path in found[:-keep]] if keep else []
    for path in doomed:
        path.unlink()
    return doomed


def _check_log_dir(log_dir: str) -> None:
    try:
        os.makedirs(log_dir, exist_ok=True)
    except OSError as error:
        raise ValueError(f"log dir {log_dir!r} cannot be created: {error}") from None
    if not os.access(log_dir, os.W_OK):
        raise ValueError(f"log dir {log_dir!r} is not writable")


def _save_checkpoint(model: Any, log_dir: str, keep_buffers: int) -> Path:
    path = Path(log_dir) / "checkpoints" / f"model_{model.num_timesteps}_steps.zip"
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    model.save_replay_buffer(_buffer_path(path, model.num_timesteps))
    prune_replay_buffers(path.parent, keep_buffers)
    return path


class PruningCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` saving the replay buffer too, then :func:`prune_replay_buffers`."""

    def __init__(self, save_freq: int, save_path: str, keep_buffers: int) -> None:
        super().__init__(save_freq, save_path, name_prefix="model", save_replay_buffer=True)
        self.keep_buffers = keep_buffers

    def _on_step(self) -> bool:
        result = super()._on_step()
        if self.n_calls % self.save_freq == 0:
            prune_replay_buffers(self.save_path, self.keep_buffers)
        return result


def _callbacks(config: TrainConfig, log_dir: str, checkpoint_every: int, keep_buffers: int, verbose: int) -> list[Any]:
    from sb3_pushgrasp.callbacks import GraspMetricsCallback

    metrics = GraspMetricsCallback(csv_path=os.path.join(log_dir, "actions.csv"), verbose=verbose)
    checkpoints = PruningCheckpointCallback(checkpoint_every, os.path.join(log_dir, "checkpoints"), keep_buffers)
    return [metrics, checkpoints, *(import_callback(path) for path in config.callbacks)]


def _tensorboard_dir(log_dir: str) -> str | None:
    """``<log_dir>/tensorboard`` where TensorBoard is installed, else None."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return os.path.join(log_dir, "tensorboard")


def _progress_bar_available() -> bool:
    try:
        import rich  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


def train(
    env_id: str = "PushGrasp-v0",
    config_path: str | None = None,
    profile: str = "auto",
    timesteps: int | None = None,
    seed: int = 0,
    log_dir: str | None = None,
    device: str = "auto",
    resume: bool = False,
    checkpoint_every: int = 500,
    keep_buffers: int = 1,
    env_overrides: dict[str, Any] | None = None,
    policy_overrides: dict[str, Any] | None = None,
    algorithm_overrides: dict[str, Any] | None = None,
    progress_bar: bool = True,
    verbose: int = 1,
) -> TrainResult:
    """Train PushGraspDQN on ``env_id`` with its config entry; see the module docstring for the files.

    :param timesteps: total actions of the run (default: the config's ``n_timesteps``).
    :param resume: continue from the newest checkpoint in ``log_dir``: the step count, the replay
        buffer and the CSV go on from there (rows logged after that checkpoint are dropped, so
        nothing is counted twice).
    :param keep_buffers: checkpointed replay buffers to keep, newest first (0 keeps all).
    :param env_overrides, policy_overrides, algorithm_overrides: keyword arguments that replace the
        config's (tests use them to shrink a run).
    """
    from sb3_pushgrasp.callbacks.grasp_metrics import truncate_csv
    from sb3_pushgrasp.dqn import PushGraspDQN

    profile = resolve_profile(profile, device)
    path = config_path or str(default_config_path(profile))
    config = load_config(path, env_id)
    config.env_kwargs.update(env_overrides or {})
    config.policy_kwargs.update(policy_overrides or {})
    config.algorithm_kwargs.update(algorithm_overrides or {})
    total = int(timesteps if timesteps is not None else config.n_timesteps)
    _check_keep_buffers(keep_buffers)
    if total < 1:
        raise ValueError(f"timesteps must be >= 1, got {total}")
    log_dir = log_dir or os.path.join("runs", f"{env_id}_{profile}_seed{seed}")
    _check_log_dir(log_dir)
    checkpoint = latest_checkpoint(log_dir) if resume else None
    if resume and checkpoint is None:
        raise ValueError(f"--resume: no checkpoint in {os.path.join(log_dir, 'checkpoints')!r}")
    env = make_env(env_id, config.env_kwargs, log_dir, seed, append_monitor=checkpoint is not None)
    if checkpoint is not None:
        steps, model_path = checkpoint
        model = PushGraspDQN.load(model_path, env=env, device=device)
        saved_buffer = _buffer_path(model_path, steps)
        if saved_buffer.exists():
            model.load_replay_buffer(saved_buffer)
        truncate_csv(os.path.join(log_dir, "actions.csv"), steps)
        model._last_obs = None  # the checkpoint's last observation belongs to the old env: start from a reset
    else:
        model = PushGraspDQN(config.policy, env, policy_kwargs=config.policy_kwargs, seed=seed, device=device,
                             verbose=verbose, tensorboard_log=_tensorboard_dir(log_dir), **config.algorithm_kwargs)
    _write_run_file(log_dir, config, profile, path, seed, total)
    remaining = total - model.num_timesteps
    interrupted = False
    try:
        if remaining > 0:
            model.learn(remaining, callback=_callbacks(config, log_dir, checkpoint_every, keep_buffers, verbose),
                        reset_num_timesteps=checkpoint is None, progress_bar=progress_bar and _progress_bar_available())
    except KeyboardInterrupt:
        interrupted = True
        saved = _save_checkpoint(model, log_dir, keep_buffers)
        print(f"interrupted at step {model.num_timesteps}: saved {saved}; continue with --resume")
    finally:
        env.close()
    final = os.path.join(log_dir, "model.zip")
    if not interrupted:
        model.save(final)
    return TrainResult(log_dir, final, model.num_timesteps, interrupted)


def _write_run_file(log_dir: str, config: TrainConfig, profile: str, path: str, seed: int, total: int) -> None:
    record = {"env_id": config.env_id, "profile": profile, "config": _portable_path(path), "seed": seed,
              "timesteps": total, **{k: v for k, v in asdict(config).items() if k != "env_id"}}
    with open(os.path.join(log_dir, "run.json"), "w", encoding="utf-8") as handle:
        json.dump(record, handle, indent=2, default=str)


def _portable_path(path: str) -> str:
    """``path`` relative to the working directory when it lies below it (so run files name no machine paths)."""
    absolute = os.path.abspath(path)
    relative = os.path.relpath(absolute)
    return absolute if relative.startswith(os.pardir) else relative


def read_run_file(model_path: str) -> dict[str, Any] | None:
    """The ``run.json`` beside a model (or its run folder, for checkpoints), or None."""
    folder = Path(model_path).resolve().parent
    for candidate in (folder / "run.json", folder.parent / "run.json"):
        if candidate.exists():
            with open(candidate, encoding="utf-8") as handle:
                return json.load(handle)
    return None
