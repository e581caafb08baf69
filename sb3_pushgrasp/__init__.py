"""sb3_pushgrasp: pushing-grasping collaboration with a dual-view DQN, for Stable-Baselines3.

Importing the package registers the env ids ``PushGrasp-v0``, ``PushGraspSingleView-v0``,
``GraspOnly-v0`` and ``PushGraspSingleReward-v0`` with Gymnasium (``gym.make("sb3_pushgrasp:PushGrasp-v0")``
imports it for you). It imports neither torch nor PyBullet: the public names below load on first
use. ``PushGraspDQN("PushGraspPolicy", env)`` finds the policy through the class's own
``policy_aliases``; for SB3's plain ``DQN`` pass the class, ``DQN(PushGraspPolicy, env)``, or import
SB3 first, as RL-Zoo does (docs/design.md §7).
"""

import sys
from typing import Any

from sb3_pushgrasp._lazy import lazy_attribute
from sb3_pushgrasp.envs.registration import register_envs

__version__ = "0.1.0"
_PUBLIC = {
    "ActionCodec": "sb3_pushgrasp.actions",
    "ChangeReward": "sb3_pushgrasp.envs.wrappers",
    "PiecewiseReward": "sb3_pushgrasp.envs.wrappers",
    "PushGraspDQN": "sb3_pushgrasp.dqn",
    "PushGraspEnv": "sb3_pushgrasp.envs.push_grasp_env",
    "PushGraspPolicy": "sb3_pushgrasp.policies.policy",
    "PushGraspQNetwork": "sb3_pushgrasp.policies.q_network",
    "keep_heap": "sb3_pushgrasp.allocator",
}
__all__ = [*_PUBLIC, "__version__"]


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _PUBLIC, name)


def __dir__() -> list[str]:
    return sorted([*globals(), *_PUBLIC])


register_envs()
if "stable_baselines3" in sys.modules:  # RL-Zoo's --gym-packages route: SB3 is loaded, DQN("PushGraspPolicy") follows
    from sb3_pushgrasp.policies.policy import add_sb3_dqn_alias

    add_sb3_dqn_alias()
