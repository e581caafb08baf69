"""A tiny env with PushGraspEnv's spaces for learning-side tests: grasp the one raised block."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_pushgrasp.actions import ActionCodec


class BlockGraspEnv(gym.Env):
    """A ``block`` x ``block`` raised block at a random place; a grasp inside it pays 1, else 0.

    Episodes last one action (with ``end_on_failure=False``: until a grasp holds). Spaces as
    PushGraspEnv's: ``color`` (3, S, S) uint8, ``height``
    (1, S, S) float32 metres, ``Discrete(P * R * S * S)``. ``info["grasp_success"]`` as the env's.
    """

    def __init__(self, size: int = 16, num_rotations: int = 4, primitives: tuple[str, ...] = ("push", "grasp"),
                 block: int = 4, end_on_failure: bool = True) -> None:
        self.codec = ActionCodec(primitives, num_rotations, size, size)
        self.size, self.block, self.end_on_failure = size, block, end_on_failure
        self.observation_space = spaces.Dict({
            "color": spaces.Box(0, 255, (3, size, size), np.uint8),
            "height": spaces.Box(0.0, 0.3, (1, size, size), np.float32),
        })
        self.action_space = spaces.Discrete(self.codec.n)
        self._corner = (0, 0)

    def _obs(self) -> dict[str, np.ndarray]:
        color = np.full((3, self.size, self.size), 60, np.uint8)
        height = np.zeros((1, self.size, self.size), np.float32)
        r, c = self._corner
        color[:, r:r + self.block, c:c + self.block] = 220
        height[:, r:r + self.block, c:c + self.block] = 0.04
        return {"color": color, "height": height}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        high = self.size - self.block + 1
        self._corner = (int(self.np_random.integers(high)), int(self.np_random.integers(high)))
        return self._obs(), {}

    def step(self, action):
        decoded = self.codec.decode(action)
        r, c = self._corner
        inside = r <= decoded.row < r + self.block and c <= decoded.col < c + self.block
        success = decoded.primitive == "grasp" and inside
        info = {"primitive": decoded.primitive, "grasp_success": success if decoded.primitive == "grasp" else None}
        return self._obs(), float(success), bool(success or self.end_on_failure), False, info
