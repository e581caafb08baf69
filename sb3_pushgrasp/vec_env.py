"""Work PushGraspDQN does while the env steps in another process: the VecEnv wrapper that makes room
for it and the mixin that does it (docs/design.md §7a, §8)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.vec_env import SubprocVecEnv, VecEnv, VecEnvWrapper

__all__ = ["BeforeStepWait", "EnvStepOverlap", "one_core_for_the_env"]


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


class EnvStepOverlap:
    """PushGraspDQN's rollouts with work done while a worker process steps the env
    (``overlap_env_step``): the next batch's target values (``next_values="target"``) or the last
    train step's gradient step (``"acted"``). Uses the DQN's buffer, options and target methods."""

    overlap_env_step: bool | str
    next_values: str
    gradient_steps: int
    double_q: bool
    train_on_newest: bool
    batch_size: int
    learning_starts: int
    num_timesteps: int
    replay_buffer: Any
    _vec_normalize_env: Any
    _defer_gradient_step: bool
    _drawn_batch: tuple[int, np.ndarray, np.ndarray] | None
    _cached_next_values: Any
    _apply_pending_step: Any

    def _overlaps(self, env: VecEnv, train_freq: TrainFreq) -> bool:
        """Whether this rollout works while ``env`` steps: ``next_values="target"`` prefetches the next batch's
        target values, ``"acted"`` runs the last train step's gradient step (the next action was chosen
        from the maps before it either way, so nothing computed changes)."""
        wanted = isinstance(env, SubprocVecEnv) if self.overlap_env_step == "auto" else bool(self.overlap_env_step)
        return (wanted and env.num_envs == 1 and train_freq == TrainFreq(1, TrainFrequencyUnit.STEP)
                and self.gradient_steps == 1 and not self.double_q and self._vec_normalize_env is None
                and hasattr(self.replay_buffer, "draw"))  # a CompactReplayBuffer (it owns its draws)

    def collect_rollouts(self, env: VecEnv, callback: Any, train_freq: TrainFreq, replay_buffer: Any,
                         action_noise: Any = None, learning_starts: int = 0, log_interval: int | None = None) -> Any:
        overlaps = self._overlaps(env, train_freq)
        self._defer_gradient_step = overlaps and self.next_values == "acted"
        if overlaps:
            env = BeforeStepWait(env, self._step_beside_env if self.next_values == "acted" else self._prefetch_next_batch)
        return super().collect_rollouts(env, callback, train_freq, replay_buffer, action_noise, learning_starts,  # type: ignore[misc]
                                        log_interval)

    def _prefetch_next_batch(self) -> None:
        """While the env steps: draw the batch the train step after this step will use (the
        buffer's :meth:`~sb3_pushgrasp.buffers.CompactReplayBuffer.draw`, as :meth:`_sample` would
        draw it then), and compute the target values of its rows that are already stored (not the newest)."""
        buffer = self.replay_buffer
        steps_after = self.num_timesteps + 1
        if steps_after <= self.learning_starts:
            return  # no train step follows this one
        newest = buffer.pos  # the slot this step's transition goes into
        stored = buffer.buffer_size if buffer.full or newest + 1 == buffer.buffer_size else newest + 1
        slots, envs = buffer.draw(self.batch_size, newest if self.train_on_newest else None, stored)
        self._drawn_batch = (steps_after, slots, envs)
        stored = slots != newest
        if not stored.any():
            return
        frame_ids = buffer.next_frame_ids(slots[stored], envs[stored])
        bootstrapped = buffer.reward_only(slots[stored], envs[stored]) == 0
        with one_core_for_the_env(), torch.inference_mode():
            self._cached_next_values(buffer.frames(frame_ids), frame_ids, bootstrapped, prefetch=True)

    def _step_beside_env(self) -> None:
        """While the env steps: the gradient step the last train step left (``next_values="acted"``)."""
        with one_core_for_the_env():
            self._apply_pending_step()
