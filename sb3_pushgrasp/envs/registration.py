"""The registered env ids: the paper's method and its three ablations (Fig. 5), and the project's method."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

__all__ = ["ENV_IDS", "METHOD_ENV_ID", "PAPER_ENV_IDS", "make_push_grasp_env", "register_envs"]

REWARDS = ("piecewise", "change", "graspability", "task")

ENV_IDS: dict[str, dict[str, Any]] = {
    "PushGrasp-v0": {"cameras": "dual", "primitives": ("push", "grasp"), "reward": "piecewise"},
    "PushGraspSingleView-v0": {"cameras": "single", "primitives": ("push", "grasp"), "reward": "piecewise"},
    "GraspOnly-v0": {"cameras": "dual", "primitives": ("grasp",), "reward": "piecewise"},
    "PushGraspSingleReward-v0": {"cameras": "dual", "primitives": ("push", "grasp"), "reward": "change"},
    # The project's own method (docs/design.md §6a): pushes paid only for a gain in graspability.
    "PushGraspGain-v0": {"cameras": "dual", "primitives": ("push", "grasp"), "reward": "graspability"},
}
PAPER_ENV_IDS = ("PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0")
METHOD_ENV_ID = "PushGraspGain-v0"  # what `sb3-pushgrasp train` trains by default


def make_push_grasp_env(reward: str = "piecewise", reward_kwargs: dict[str, Any] | None = None, **kwargs: Any) -> gym.Env:
    """A :class:`PushGraspEnv` with a reward wrapper.

    :param reward: ``"piecewise"`` (the paper's), ``"change"`` (the traditional single reward),
        ``"graspability"`` (the project's: pushes paid only for a gain in graspability) or
        ``"task"`` (the env's own: 1 per successful grasp).
    :param reward_kwargs: keyword arguments of the reward wrapper (``bands`` of ``PiecewiseReward``, ...).
    :param kwargs: :class:`PushGraspEnv` keyword arguments.
    """
    from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv  # PyBullet loads with the first env
    from sb3_pushgrasp.envs.wrappers import ChangeReward, GraspabilityReward, PiecewiseReward

    if reward not in REWARDS:
        raise ValueError(f"unknown reward {reward!r}; allowed: {', '.join(REWARDS)}")
    if reward_kwargs and reward == "task":
        raise ValueError(f"reward 'task' takes no reward_kwargs, got {sorted(reward_kwargs)}")
    env: gym.Env = PushGraspEnv(**kwargs)
    if reward == "piecewise":
        env = PiecewiseReward(env, **(reward_kwargs or {}))
    elif reward == "change":
        env = ChangeReward(env, **(reward_kwargs or {}))
    elif reward == "graspability":
        env = GraspabilityReward(env, **{"num_rotations": kwargs.get("num_rotations", 16), **(reward_kwargs or {})})
    return env


def register_envs() -> None:
    """Register every id in :data:`ENV_IDS` (once; importing ``sb3_pushgrasp`` does it)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="sb3_pushgrasp.envs.registration:make_push_grasp_env", kwargs=dict(kwargs))
