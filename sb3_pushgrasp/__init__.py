"""sb3_pushgrasp: pushing-grasping collaboration with a dual-view DQN, for Stable-Baselines3.

Importing the package registers the env ids ``PushGrasp-v0``, ``PushGraspSingleView-v0``,
``GraspOnly-v0`` and ``PushGraspSingleReward-v0`` with Gymnasium, and the policy alias
``"PushGraspPolicy"`` with SB3's ``DQN`` and with ``PushGraspDQN``.
"""

from stable_baselines3 import DQN

from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.dqn import PushGraspDQN
from sb3_pushgrasp.envs import ChangeReward, PiecewiseReward, PushGraspEnv, register_envs
from sb3_pushgrasp.policies.policy import PushGraspPolicy
from sb3_pushgrasp.policies.q_network import PushGraspQNetwork

__version__ = "0.1.0"
__all__ = [
    "ActionCodec",
    "ChangeReward",
    "PiecewiseReward",
    "PushGraspDQN",
    "PushGraspEnv",
    "PushGraspPolicy",
    "PushGraspQNetwork",
    "__version__",
]

register_envs()
DQN.policy_aliases["PushGraspPolicy"] = PushGraspPolicy  # DQN("PushGraspPolicy", env) works too
