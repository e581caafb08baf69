"""A VecEnv wrapper PushGraspDQN uses to work while the env steps in another process."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

__all__ = ["BeforeStepWait", "one_core_for_the_env"]


@contextmanager
def one_core_for_the_env() -> Iterator[None]:
    """torch on one thread fewer (at least one) inside: the env's worker process has that core."""
    threads = torch.get_num_threads()
    torch.set_num_threads(max(1, threads - 1))
    try:
        yield
    finally:
        torch.set_num_threads(threads)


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
