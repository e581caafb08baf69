"""A VecEnv wrapper PushGraspDQN uses to work while the env steps in another process."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

__all__ = ["BeforeStepWait"]


class BeforeStepWait(VecEnvWrapper):
    """``venv`` with ``hook()`` run after the actions are sent and before waiting for the step
    (for an env stepping in another process, the hook runs while it steps)."""

    def __init__(self, venv: VecEnv, hook: Any) -> None:
        super().__init__(venv)
        self._hook = hook

    def reset(self) -> Any:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        self._hook()
        return self.venv.step_wait()
