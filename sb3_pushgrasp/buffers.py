"""CompactReplayBuffer: each observation stored once, losslessly compressed, memory that grows
with what is stored.

SB3's ``DictReplayBuffer`` keeps every observation twice (as ``obs`` and as the previous step's
``next_obs``) and preallocates the whole buffer: 175,636 bytes per transition at 112 x 112, and a
checkpoint writes all of it even when nearly empty. Here a transition holds two frame ids; the
next observation of a step is the observation of the following step of the same env and is
stored once. Frames are zlib-compressed bytes (colour heightmaps are mostly flat table, heights
mostly a flat 0), decoded bit for bit when sampled: what the network trains on is exactly what
the env returned, float32 heights included. A frame lives while a transition refers to it.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer, DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from sb3_pushgrasp.info import NO_FUTURE_VALUE

__all__ = ["CompactReplayBuffer", "sample_newest_first"]

Frame = tuple[bytes, ...]  # one compressed array per observation key, in the space's key order


class CompactReplayBuffer(DictReplayBuffer):
    """A ``DictReplayBuffer`` (same constructor, ``add``, ``sample``) that stores each observation
    once, zlib-compressed, and only what it holds.

    :param buffer_size: transitions kept (over all envs), oldest dropped first.
    :param observation_space: a ``Dict`` space.
    :param optimize_memory_usage: must be False: observations are stored once already.
    :param handle_timeout_termination: as SB3's: a truncated step's ``done`` is not a terminal one.
    :param compression_level: zlib level, 1 (fast, the default) to 9.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        device: torch.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        compression_level: int = 1,
    ) -> None:
        if not isinstance(observation_space, spaces.Dict):
            raise ValueError(f"CompactReplayBuffer needs a Dict observation space, got {type(observation_space).__name__}")
        if optimize_memory_usage:
            raise ValueError("CompactReplayBuffer stores each observation once already: optimize_memory_usage must be False")
        if not 1 <= compression_level <= 9:
            raise ValueError(f"compression_level must be in [1, 9], got {compression_level!r}")
        BaseBuffer.__init__(self, buffer_size, observation_space, action_space, device, n_envs=n_envs)
        self.buffer_size = max(buffer_size // n_envs, 1)
        self.optimize_memory_usage = False
        self.handle_timeout_termination = handle_timeout_termination
        self.compression_level = compression_level
        slots = (self.buffer_size, self.n_envs)
        self.actions = np.zeros((*slots, self.action_dim), dtype=self._maybe_cast_dtype(action_space.dtype))
        self.rewards = np.zeros(slots, dtype=np.float32)
        self.dones = np.zeros(slots, dtype=np.float32)
        self.timeouts = np.zeros(slots, dtype=np.float32)
        self.no_future = np.zeros(slots, dtype=np.float32)  # info["no_future_value"]: no bootstrapped future
        self.surprise = np.full(slots, np.nan, dtype=np.float32)  # |TD error| at the slot's last train step
        self.acted_values = np.full(slots, np.nan, dtype=np.float32)  # PushGraspDQN next_values="acted": V(s')
        self.obs_ids = np.full(slots, -1, dtype=np.int64)
        self.next_ids = np.full(slots, -1, dtype=np.int64)
        self._keys = list(observation_space.spaces)
        self._frames: dict[int, Frame] = {}
        self._refs: dict[int, int] = {}
        self._new_id = 0
        # Per env: (frame id, arrays) of the last next observation while its episode goes on.
        self._pending: list[tuple[int, dict[str, np.ndarray]] | None] = [None] * self.n_envs
        self.last_sampled_next_ids: np.ndarray | None = None  # frame ids of the last sample's next observations

    # -- frames ---------------------------------------------------------------------------------
    def _encode(self, observation: dict[str, np.ndarray]) -> Frame:
        return tuple(zlib.compress(np.ascontiguousarray(observation[key]).tobytes(), self.compression_level)
                     for key in self._keys)

    def _decode(self, frame_id: int) -> dict[str, np.ndarray]:
        frame = self._frames[frame_id]
        return {key: np.frombuffer(zlib.decompress(blob), dtype=self.observation_space[key].dtype).reshape(self.obs_shape[key])
                for key, blob in zip(self._keys, frame, strict=True)}

    def _store(self, observation: dict[str, np.ndarray]) -> int:
        frame_id = self._new_id
        self._new_id += 1
        self._frames[frame_id] = self._encode(observation)
        self._refs[frame_id] = 0
        return frame_id

    def _hold(self, frame_id: int) -> int:
        self._refs[frame_id] += 1
        return frame_id

    def _release(self, frame_id: int) -> None:
        if frame_id < 0:
            return
        self._refs[frame_id] -= 1
        if self._refs[frame_id] == 0:
            del self._refs[frame_id], self._frames[frame_id]

    def _observation_id(self, env: int, observation: dict[str, np.ndarray]) -> int:
        """The id of ``observation``: the env's pending next observation where it is that one."""
        pending = self._pending[env]
        if pending is not None and all(np.array_equal(observation[k], pending[1][k]) for k in self._keys):
            return self._hold(pending[0])
        return self._hold(self._store(observation))

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickle; a buffer saved before ``no_future`` (``surprise``, ``acted_values``) existed gets it as zeros (NaN).
        One without the arrays every version has is refused with a ``ValueError``."""
        missing = [key for key in ("actions", "rewards", "dones", "obs_ids", "next_ids", "_frames", "_refs", "_keys")
                   if key not in state]
        if missing:
            raise ValueError(f"not a CompactReplayBuffer this version can read: it lacks {', '.join(missing)}")
        self.__dict__.update(state)
        if "no_future" not in state:
            self.no_future = np.zeros_like(self.dones)
        for key in ("surprise", "acted_values"):
            if key not in state:
                setattr(self, key, np.full_like(self.dones, np.nan))

    # -- SB3's buffer interface -------------------------------------------------------------------
    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        next_obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one step of every env (arrays with a leading ``n_envs`` axis, as SB3 passes them)."""
        for env in range(self.n_envs):
            current = {key: np.array(obs[key][env]).reshape(self.obs_shape[key]) for key in self._keys}
            following = {key: np.array(next_obs[key][env]).reshape(self.obs_shape[key]) for key in self._keys}
            obs_id = self._observation_id(env, current)
            next_id = self._hold(self._store(following))
            self._release(int(self.obs_ids[self.pos, env]))  # the transition this slot held before
            self._release(int(self.next_ids[self.pos, env]))
            self.obs_ids[self.pos, env], self.next_ids[self.pos, env] = obs_id, next_id
            self._pending[env] = None if done[env] else (next_id, following)
        self.actions[self.pos] = np.array(action).reshape((self.n_envs, self.action_dim))
        self.rewards[self.pos] = np.array(reward)
        self.dones[self.pos] = np.array(done)
        if self.handle_timeout_termination:
            self.timeouts[self.pos] = np.array([info.get("TimeLimit.truncated", False) for info in infos])
        self.no_future[self.pos] = np.array([bool(info.get(NO_FUTURE_VALUE, False)) for info in infos])
        self.surprise[self.pos] = np.nan  # not trained yet
        self.acted_values[self.pos] = np.nan
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def _get_samples(  # type: ignore[override]
        self,
        batch_inds: np.ndarray,
        env: VecNormalize | None = None,
        env_indices: np.ndarray | None = None,
    ) -> DictReplayBufferSamples:
        """The transitions at slots ``batch_inds``, of envs ``env_indices`` (drawn uniformly, as
        SB3 draws them, when not given)."""
        if env_indices is None:
            env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        # Frame ids are never reused, so a next observation's id names it for the buffer's life.
        self.last_sampled_next_ids = self.next_ids[batch_inds, env_indices].copy()
        observations = self._stack(self.obs_ids[batch_inds, env_indices], env)
        next_observations = self._stack(self.next_ids[batch_inds, env_indices], env)
        dones = self.reward_only(batch_inds, env_indices)
        return DictReplayBufferSamples(
            observations=observations,
            actions=self.to_torch(self.actions[batch_inds, env_indices]),
            next_observations=next_observations,
            dones=self.to_torch(dones).reshape(-1, 1),
            rewards=self.to_torch(self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env)),
        )

    def draw(self, batch_size: int, newest: int | None = None, stored: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The ``(slots, envs)`` of a batch, drawn with the same calls to NumPy's global generator,
        in the same order, as SB3's ``ReplayBuffer.sample``: slots uniform among the ``stored`` ones
        (default: those filled now), then an env per slot. ``newest``: the first slot replaced by
        this one (VPG's habit of learning from each action right after it). Drawn ahead (while the
        env steps) and then read with :meth:`samples_at`, a batch is the one ``sample`` would have given."""
        if stored is None:
            stored = self.buffer_size if self.full else self.pos
        slots = np.random.randint(0, stored, size=batch_size)
        if newest is not None:
            slots[0] = newest
        return slots, np.random.randint(0, high=self.n_envs, size=(batch_size,))

    def reward_only(self, batch_inds: np.ndarray, env_indices: np.ndarray) -> np.ndarray:
        """1.0 where a transition's target is its reward alone (an episode's end other than a
        timeout, or a step without future value), else 0.0: the samples' ``dones``."""
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        return np.maximum(dones, self.no_future[batch_inds, env_indices])

    def samples_at(self, slots: np.ndarray, envs: np.ndarray, env: VecNormalize | None = None) -> DictReplayBufferSamples:
        """The transitions at ``slots`` of ``envs`` (from :meth:`draw`)."""
        return self._get_samples(slots, env=env, env_indices=envs)

    def next_frame_ids(self, batch_inds: np.ndarray, env_indices: np.ndarray) -> np.ndarray:
        """Frame ids of the next observations at slots ``batch_inds`` of envs ``env_indices``."""
        return self.next_ids[batch_inds, env_indices].copy()

    def frames(self, frame_ids: np.ndarray) -> dict[str, torch.Tensor]:
        """Decoded observations ``{key: (len(frame_ids), ...)}`` of stored frames, not normalised."""
        return self._stack(frame_ids, None)

    def _stack(self, frame_ids: np.ndarray, env: VecNormalize | None) -> dict[str, torch.Tensor]:
        decoded = [self._decode(int(i)) for i in frame_ids]
        batch = {key: np.stack([d[key] for d in decoded]) for key in self._keys}
        normalized = self._normalize_obs(batch, env)
        assert isinstance(normalized, dict)
        return {key: self.to_torch(value) for key, value in normalized.items()}

    def reset(self) -> None:
        """Forget every transition and frame."""
        super().reset()
        self.obs_ids.fill(-1)
        self.next_ids.fill(-1)
        self.surprise.fill(np.nan)
        self.acted_values.fill(np.nan)
        self._frames.clear()
        self._refs.clear()
        self._pending = [None] * self.n_envs

    # -- accounting -----------------------------------------------------------------------------
    @property
    def frames_stored(self) -> int:
        """Distinct observations held."""
        return len(self._frames)

    def stored_bytes(self) -> int:
        """Bytes held: compressed frames plus the per-slot arrays (actions, rewards, flags, ids)."""
        frames = sum(len(blob) for frame in self._frames.values() for blob in frame)
        arrays = sum(a.nbytes for a in (self.actions, self.rewards, self.dones, self.timeouts, self.no_future, self.obs_ids,
                                        self.next_ids, self.surprise, self.acted_values))
        return frames + arrays

    @classmethod
    def from_buffer(cls, old: DictReplayBuffer, compression_level: int = 1) -> CompactReplayBuffer:
        """The transitions of a plain ``DictReplayBuffer`` (an old checkpoint's), in the same slots."""
        new = cls(old.buffer_size * old.n_envs, old.observation_space, old.action_space, old.device, old.n_envs,
                  handle_timeout_termination=old.handle_timeout_termination, compression_level=compression_level)
        for pos in range(old.buffer_size if old.full else old.pos):
            obs = {key: value[pos] for key, value in old.observations.items()}
            next_obs = {key: value[pos] for key, value in old.next_observations.items()}
            infos = [{"TimeLimit.truncated": bool(t)} for t in old.timeouts[pos]]
            new.add(obs, next_obs, old.actions[pos], old.rewards[pos], old.dones[pos], infos)
        new.timeouts[:] = old.timeouts
        new.pos, new.full = old.pos, old.full
        newest = (old.pos - 1) % old.buffer_size  # the last step added: its next observation may come again
        new._pending = [None if old.size() == 0 or old.dones[newest, env] else
                        (int(new.next_ids[newest, env]), {k: v[newest, env] for k, v in old.next_observations.items()})
                        for env in range(new.n_envs)]
        return new


def sample_newest_first(buffer: ReplayBuffer, batch_size: int, env: VecNormalize | None = None,
                        newest_first: bool = True) -> Any:
    """A batch from an SB3 buffer: its own uniform draw, the first row replaced by the newest
    transition where ``newest_first``."""
    if not newest_first:
        return buffer.sample(batch_size, env=env)
    slots = np.random.randint(0, buffer.size(), size=batch_size)
    slots[0] = (buffer.pos - 1) % buffer.buffer_size
    return buffer._get_samples(slots, env=env)
