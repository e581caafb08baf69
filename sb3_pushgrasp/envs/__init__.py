"""Gymnasium side: the env, reward-shaping wrappers and the registered ids (loaded on first use)."""

from typing import Any

from sb3_pushgrasp._lazy import lazy_attribute

_PUBLIC = {
    "ENV_IDS": "sb3_pushgrasp.envs.registration",
    "make_push_grasp_env": "sb3_pushgrasp.envs.registration",
    "register_envs": "sb3_pushgrasp.envs.registration",
    "ChangeReward": "sb3_pushgrasp.envs.wrappers",
    "PiecewiseReward": "sb3_pushgrasp.envs.wrappers",
    "PushGraspEnv": "sb3_pushgrasp.envs.push_grasp_env",
}
__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _PUBLIC, name)


def __dir__() -> list[str]:
    return sorted([*globals(), *_PUBLIC])
