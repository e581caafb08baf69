"""The next-state values of PushGraspDQN's targets (docs/design.md §8).

- ``"target"`` (SB3's DQN, the paper's ids): ``max_a' Q(s', a'; theta-)`` by the target network at
  every draw, each frame's value computed once per target network and cached (exact: a value does
  not depend on its batch or on when it was computed).
- ``"acted"`` (VPG's stored labels): ``max_a' Q(s', a'; theta)`` by the online network when its
  transition is first trained on, almost always as the newest row right after the action, and
  kept with the transition in the buffer for every later draw. The newest row's next state is the
  state the next action is chosen on, so its 16-rotation maps serve that choice too: an action
  then costs one full forward instead of one per choice and one per drawn next state. The choice
  is made with the weights before the gradient step (as VPG's), and the target network is unused.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

__all__ = ["NEXT_VALUES", "NextValues"]

NEXT_VALUES = ("target", "acted")


class NextValues:
    """PushGraspDQN's targets ``r + (1 - done) * gamma * V(s')`` by its ``next_values`` rule.

    Uses the DQN's ``q_net``, ``q_net_target``, ``replay_buffer``, ``_batch_slots`` (the sampled
    rows' slots and envs, set by ``_sample``) and ``_last_obs``."""

    next_values: str
    _next_values: dict[int, torch.Tensor]  # frame id -> max Q(s'; theta-), for one target network
    _next_value_version: tuple[int, ...] | None
    _prefetched: set[int]
    _target_updates: int
    _stashed_maps: tuple[int, dict[str, np.ndarray], torch.Tensor] | None  # (step, observation, Q (1, A))
    target_values_computed: int
    target_values_reused: int
    target_values_prefetched: int
    q_net: Any
    q_net_target: Any
    replay_buffer: Any
    gamma: float
    double_q: bool
    num_timesteps: int
    _batch_slots: tuple[np.ndarray, np.ndarray]
    _vec_normalize_env: Any
    _last_obs: Any

    def _targets(self, replay_data: Any) -> torch.Tensor:
        """The batch's targets ``(B,)``, a normal tensor usable in the loss's autograd graph."""
        discounts = replay_data.discounts if getattr(replay_data, "discounts", None) is not None else self.gamma
        with torch.inference_mode():  # cheaper than no_grad: no version counters on the large maps
            if self.next_values == "acted":
                next_value = self._acted_next_values(replay_data)
            else:
                next_value = self._target_next_values(replay_data)
            target = (replay_data.rewards + (1 - replay_data.dones) * discounts * next_value).reshape(-1)
        return target.clone()

    # -- "target": the target network's, cached per frame -----------------------------------------
    def _target_next_values(self, replay_data: Any) -> torch.Tensor:
        frame_ids = getattr(self.replay_buffer, "last_sampled_next_ids", None)
        # No cache where a value could change without the target network changing: double Q
        # (the online network picks), or VecNormalize (the same frame normalised anew).
        if (self.double_q or self._vec_normalize_env is not None or frame_ids is None
                or len(frame_ids) != len(replay_data.rewards)):
            return self._batch_next_values(replay_data.next_observations)
        return self._cached_next_values(replay_data.next_observations, frame_ids, replay_data.dones.reshape(-1) == 0)

    def _batch_next_values(self, next_observations: dict[str, torch.Tensor]) -> torch.Tensor:
        """``max_a' Q(s', a'; theta-)`` (or double-Q's value) for a batch, ``(B, 1)``."""
        next_q = self.q_net_target(next_observations)
        if self.double_q:
            best = self.q_net(next_observations).argmax(dim=1, keepdim=True)
            return torch.gather(next_q, 1, best)
        return next_q.max(dim=1, keepdim=True).values

    def _cached_next_values(self, next_observations: dict[str, torch.Tensor], frame_ids: np.ndarray,
                            bootstrapped: np.ndarray | torch.Tensor, prefetch: bool = False) -> torch.Tensor:
        """``max_a' Q(s', a'; theta-)`` ``(B, 1)``, each frame's once per target network (frame ids
        are never reused), each alone (a value does not depend on its batch; a resumed run, its cache
        empty, gets the same); 0, uncomputed, for rows not ``bootstrapped`` (targets of their reward
        alone). ``prefetch``: ahead for the next train step, which counts them as computed."""
        version = (id(self.replay_buffer), self._target_updates)  # frame ids are per buffer
        if self._next_value_version != version:
            self._next_value_version, self._next_values = version, {}
            self._prefetched.clear()
        values = self._next_values
        rows = [row for row in range(len(frame_ids)) if bootstrapped[row]]
        for row, frame in zip(rows, frame_ids[rows].tolist(), strict=True):
            if frame in values:
                if not prefetch and frame in self._prefetched:
                    self._prefetched.discard(frame)
                    self.target_values_computed += 1
                elif not prefetch:
                    self.target_values_reused += 1
                continue
            single = {key: value[row:row + 1] for key, value in next_observations.items()}
            values[frame] = self.q_net_target(single).max()
            if prefetch:
                self._prefetched.add(frame)
                self.target_values_prefetched += 1
            else:
                self.target_values_computed += 1
        next_values = torch.zeros(len(frame_ids), 1)
        next_values[rows, 0] = torch.tensor([values[frame] for frame in frame_ids[rows].tolist()])
        return next_values

    # -- "acted": the online network's, stored with the transition --------------------------------
    def _acted_next_values(self, replay_data: Any) -> torch.Tensor:
        """``(B, 1)``: each bootstrapped row's stored value, computed now (and stored) where the
        buffer has none yet; 0 for rows whose target is their reward alone."""
        buffer = self.replay_buffer
        slots, envs = self._batch_slots
        bootstrapped = (replay_data.dones.reshape(-1) == 0).cpu().numpy()
        stored = buffer.acted_values[slots, envs]  # a copy: rows are filled in below
        missing = bootstrapped & np.isnan(stored)
        self.target_values_reused += int((bootstrapped & ~missing).sum())
        for row in np.nonzero(missing)[0]:
            slot, env = int(slots[row]), int(envs[row])
            if np.isnan(buffer.acted_values[slot, env]):  # not a repeat of a row computed just now
                single = {key: value[row:row + 1] for key, value in replay_data.next_observations.items()}
                maps = self._online_q(single)
                buffer.acted_values[slot, env] = float(maps.max())
                self.target_values_computed += 1
                self._stash_if_acted_on(slot, env, maps)
            stored[row] = buffer.acted_values[slot, env]
        stored[~bootstrapped] = 0.0
        return torch.as_tensor(stored).reshape(-1, 1)

    def _online_q(self, observation: dict[str, torch.Tensor]) -> torch.Tensor:
        """The online network's Q values ``(1, A)`` in eval mode (its inference copies)."""
        training = self.q_net.training
        self.q_net.set_training_mode(False)
        try:
            return self.q_net(observation)
        finally:
            self.q_net.set_training_mode(training)

    def _stash_if_acted_on(self, slot: int, env: int, maps: torch.Tensor) -> None:
        """Keep ``maps`` for the next choice where they are of the observation it acts on: the
        newest transition's next state, its episode going on, one env."""
        buffer = self.replay_buffer
        newest = (buffer.pos - 1) % buffer.buffer_size
        pending = buffer._pending[env]
        if (slot == newest and buffer.n_envs == 1 and pending is not None
                and pending[0] == buffer.next_ids[slot, env] and isinstance(self._last_obs, dict)):
            self._stashed_maps = (self.num_timesteps, {k: np.asarray(v) for k, v in self._last_obs.items()}, maps)

    def _take_stashed_maps(self, observation: dict[str, np.ndarray]) -> torch.Tensor | None:
        """The stashed Q ``(1, A)`` where they are of ``observation`` at this step, once; else None."""
        stashed, self._stashed_maps = self._stashed_maps, None
        if stashed is None or stashed[0] != self.num_timesteps:
            return None
        same = all(np.array_equal(np.asarray(observation[k]), v) for k, v in stashed[1].items())
        return stashed[2] if same else None
