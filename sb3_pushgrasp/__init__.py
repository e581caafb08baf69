"""sb3_pushgrasp: pushing-grasping collaboration with a dual-view DQN, for Stable-Baselines3.

Importing the package registers the env ids ``PushGrasp-v0``, ``PushGraspSingleView-v0``,
``GraspOnly-v0`` and ``PushGraspSingleReward-v0`` with Gymnasium.
"""

from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.envs import ChangeReward, PiecewiseReward, PushGraspEnv, register_envs

__version__ = "0.1.0"
__all__ = ["ActionCodec", "ChangeReward", "PiecewiseReward", "PushGraspEnv", "__version__"]

register_envs()
