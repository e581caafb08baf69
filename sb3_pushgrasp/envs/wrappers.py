"""Reward shaping from the info contract (docs/design.md §5-§6): works on any env that keeps it.

No reward pays for losing objects: a step whose ``info["objects_out_step"]`` is above 0 (an
object left the workspace) gets the wrapper's failure value, whatever else it did.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from sb3_pushgrasp.info import NO_FUTURE_VALUE
from sb3_pushgrasp.vision.graspability import graspable_pairs
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, OCCUPIED_HEIGHT

__all__ = ["DEFAULT_BANDS", "NO_FUTURE_VALUE", "ChangeReward", "GraspabilityReward", "PiecewiseReward", "lost_objects"]

# (low, high, reward) on the rate of pixel change tau; the last band includes its upper bound.
DEFAULT_BANDS: tuple[tuple[float, float, float], ...] = ((0.10, 0.24, 0.3), (0.24, 0.40, 0.5), (0.40, 1.00, 0.7))


class PiecewiseReward(gym.Wrapper):
    """The paper's piecewise reward.

    Grasp: ``grasp_success`` (+1) or ``grasp_failure`` (-1). Push: the reward of the band
    ``[low, high)`` that holds ``info["change_ratio"]`` (the last band closed at ``high``),
    otherwise ``push_otherwise`` (-0.1). A step that sent an object out of the workspace gets
    ``lost_object`` (default: the failure value of its primitive, -1 for a grasp and -0.1 for a push).

    :param bands: ``(low, high, reward)`` triples, sorted and not overlapping.
    :param lost_object: reward of a step that lost an object, or None for the primitive's failure value.
    """

    def __init__(self, env: gym.Env, bands: Sequence[tuple[float, float, float]] = DEFAULT_BANDS,
                 grasp_success: float = 1.0, grasp_failure: float = -1.0, push_otherwise: float = -0.1,
                 lost_object: float | None = None) -> None:
        super().__init__(env)
        bands = tuple((float(lo), float(hi), float(r)) for lo, hi, r in bands)
        for (lo, hi, _), following in zip(bands, (*bands[1:], None), strict=True):
            if not lo < hi or (following is not None and following[0] < hi):
                raise ValueError(f"bands must be sorted, non-overlapping (low < high) triples, got {bands!r}")
        self.bands = bands
        self.grasp_success = grasp_success
        self.grasp_failure = grasp_failure
        self.push_otherwise = push_otherwise
        self.lost_object = lost_object

    def reward(self, info: dict[str, Any]) -> float:
        """The shaped reward of one step's ``info``."""
        if lost_objects(info):
            if self.lost_object is not None:
                return self.lost_object
            return self.grasp_failure if info["primitive"] == "grasp" else self.push_otherwise
        if info["primitive"] == "grasp":
            return self.grasp_success if info["grasp_success"] else self.grasp_failure
        tau = float(info["change_ratio"])
        for index, (low, high, value) in enumerate(self.bands):
            last = index == len(self.bands) - 1
            if low <= tau < high or (last and tau == high):
                return value
        return self.push_otherwise

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, _, terminated, truncated, info = self.env.step(action)
        return observation, self.reward(info), terminated, truncated, info


def lost_objects(info: dict[str, Any]) -> bool:
    """Whether the step of ``info`` sent an object out of the workspace."""
    return int(info.get("objects_out_step", 0)) > 0


class ChangeReward(gym.Wrapper):
    """The traditional single reward: a successful grasp 1; a push that changed the scene 0.5; else 0
    (a step that lost an object: 0).

    :param change_threshold: changed pixels that count as a change (default: 300 at 224 x 224,
        scaled with the heightmap area read from the observation space).
    """

    def __init__(self, env: gym.Env, grasp_reward: float = 1.0, push_reward: float = 0.5,
                 change_threshold: int | None = None) -> None:
        super().__init__(env)
        if change_threshold is None:
            from sb3_pushgrasp.envs.push_grasp_env import change_threshold_pixels

            size = env.observation_space["height"].shape[-1]  # type: ignore[index]
            change_threshold = change_threshold_pixels(size)
        if change_threshold < 1:
            raise ValueError(f"change_threshold must be >= 1 pixel, got {change_threshold!r}")
        self.change_threshold = change_threshold
        self.grasp_reward = grasp_reward
        self.push_reward = push_reward

    def reward(self, info: dict[str, Any]) -> float:
        """The single reward of one step's ``info``."""
        if lost_objects(info):
            return 0.0
        if info["primitive"] == "grasp":
            return self.grasp_reward if info["grasp_success"] else 0.0
        return self.push_reward if info["changed_pixels"] > self.change_threshold else 0.0

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, _, terminated, truncated, info = self.env.step(action)
        return observation, self.reward(info), terminated, truncated, info


class GraspabilityReward(PiecewiseReward):
    """The project's reward (docs/design.md §6a): the paper's piecewise reward, except that a push
    earns its band only where it made grasps possible.

    A push *gains* when the graspable (rotation, pixel) pairs of the height map
    (:func:`~sb3_pushgrasp.vision.graspability.graspable_pairs`: both open pads land on nothing
    above the fingertips) rose by at least ``min_gain`` of the occupied pairs before it. A push
    that gained nothing earns ``push_otherwise`` (-0.1), and its info says ``no_future_value``: a
    learner that honours it (:class:`~sb3_pushgrasp.buffers.CompactReplayBuffer`, PushGraspDQN's
    default) learns that step's reward alone, so pushing about without progress is worth nothing
    later. Grasps and lost objects are paid as by :class:`PiecewiseReward`. Adds to ``info``:
    ``graspable_pairs`` (after the step, or None after a grasp), ``graspability_gain`` (a push's
    rise as a share of the occupied pairs before it) and ``no_future_value``.

    :param min_gain: the rise that counts as a gain (default 0.02: 2 % of the occupied pairs).
    :param num_rotations: the closing directions the measure tries (the env's own by default 16).
    :param resolution: metres per heightmap pixel (default: the default workspace's width / S).
    Other arguments are :class:`PiecewiseReward`'s.
    """

    def __init__(self, env: gym.Env, min_gain: float = 0.02, num_rotations: int = 16, resolution: float | None = None,
                 **piecewise: Any) -> None:
        super().__init__(env, **piecewise)
        if not (isinstance(min_gain, (int, float)) and 0 < min_gain <= 1):
            raise ValueError(f"min_gain must be in (0, 1], got {min_gain!r}")
        size = env.observation_space["height"].shape[-1]  # type: ignore[index]
        self.min_gain = float(min_gain)
        self.num_rotations = num_rotations
        self.resolution = resolution if resolution is not None else (DEFAULT_BOUNDS.x[1] - DEFAULT_BOUNDS.x[0]) / size
        self._height: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._height = np.asarray(observation["height"][0])
        return observation, info

    def gain(self, before: np.ndarray, after: np.ndarray) -> tuple[int, float]:
        """Graspable pairs after, and their rise from ``before`` as a share of the occupied pairs
        before (``(S, S)`` height maps, metres)."""
        pairs_before = int(graspable_pairs(before, self.resolution, self.num_rotations).sum())
        pairs_after = int(graspable_pairs(after, self.resolution, self.num_rotations).sum())
        occupied = int(np.count_nonzero(before > OCCUPIED_HEIGHT)) * self.num_rotations
        return pairs_after, (pairs_after - pairs_before) / max(occupied, 1)

    def reward(self, info: dict[str, Any]) -> float:
        if info["primitive"] == "push" and not lost_objects(info) and info["graspability_gain"] < self.min_gain:
            info[NO_FUTURE_VALUE] = True
            return self.push_otherwise
        return super().reward(info)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._height is None:
            raise RuntimeError("call reset() before step()")
        observation, _, terminated, truncated, info = self.env.step(action)
        after = np.asarray(observation["height"][0])
        pairs, gain = self.gain(self._height, after) if info["primitive"] == "push" else (None, 0.0)
        info.update(graspable_pairs=pairs, graspability_gain=gain, **{NO_FUTURE_VALUE: False})
        self._height = after
        return observation, self.reward(info), terminated, truncated, info
