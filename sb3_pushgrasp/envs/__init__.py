"""Gymnasium side: the env, reward-shaping wrappers and the registered ids."""

from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv
from sb3_pushgrasp.envs.registration import ENV_IDS, make_push_grasp_env, register_envs
from sb3_pushgrasp.envs.wrappers import ChangeReward, PiecewiseReward

__all__ = ["ENV_IDS", "ChangeReward", "PiecewiseReward", "PushGraspEnv", "make_push_grasp_env", "register_envs"]
