"""PushGraspDQN: SB3's DQN with VPG's selective train step and primitive-wise exploration (docs/design.md §8)."""

from __future__ import annotations

from typing import Any, ClassVar, cast

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3 import DQN
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule

from sb3_pushgrasp.actions import PRIMITIVE_NAMES, ActionCodec
from sb3_pushgrasp.buffers import CompactReplayBuffer, sample_newest_first
from sb3_pushgrasp.exploration import COLOR_RULES, PUSH_RULES, explore_at_objects, heightmap_resolution, memory_candidates
from sb3_pushgrasp.failure_memory import TrainingMemory, predict_with_memory
from sb3_pushgrasp.files import SafeModelFiles
from sb3_pushgrasp.learner_options import EXPLORATIONS, LOSSES, check_learner_options
from sb3_pushgrasp.policies.policy import PushGraspPolicy
from sb3_pushgrasp.policies.q_network import PushGraspQNetwork
from sb3_pushgrasp.surprise import surprising_slot
from sb3_pushgrasp.target_values import NEXT_VALUES, NextValues
from sb3_pushgrasp.vec_env import EnvStepOverlap

__all__ = ["EXPLORATIONS", "LOSSES", "NEXT_VALUES", "PushGraspDQN"]


class PushGraspDQN(SafeModelFiles, NextValues, EnvStepOverlap, DQN):
    """DQN for :class:`PushGraspPolicy`, the paper's hyper-parameters by default; files as :class:`SafeModelFiles`.

    The train step computes the current Q only for each sample's executed primitive and
    rotation (one rotated forward per sample), the target ``r + gamma max_a' Q(s', a'; theta-)``
    over all actions with the target network.

    :param exploration: what an eps step does (docs/design.md §8). ``"object"`` (default): a random
        primitive and rotation at a random occupied pixel; ``"beside"``: grasps so, pushes from the
        table beside an object towards it; ``"shear"``: pushes along touching objects' boundary, else as
        ``"beside"``; ``"access"``: pushes as ``"shear"``, grasps where the open pads land on free space;
        ``"primitive"`` (VPG's): a random primitive, then its best pixel and rotation;
        ``"uniform"`` (SB3's). The warm-up before ``learning_starts`` explores so too.
    :param double_q: choose the next action with the online network, value it with the target one.
    :param loss: ``"huber"`` (SB3's) or ``"mse"`` (the paper's eq. 4).
    :param grasp_symmetry: also train the opposite rotation of each grasp on the same target.
    :param train_on_newest: every batch's first row is the newest transition (VPG learns from each
        action right after it), the others drawn as SB3 draws them.
    :param surprise_replay: the second row of each batch is VPG's surprising one: a past action of
        the newest's primitive with the other outcome, likelier the larger its last TD error
        (:mod:`sb3_pushgrasp.surprise`); needs ``train_on_newest`` and a ``CompactReplayBuffer``.
    :param grasp_first: for this many first steps every action is a grasp, greedy or exploring
        (Xu et al. 2021 train grasping first, then pushing against it); 0 (default): off.
    :param training_memory: None (default): greedy training actions are the plain argmax. N: they go
        through the failure memory the evaluation acts with (``failure_memory.TrainingMemory``),
        after N grasps refused by an unchanged scene the best untried push (0: no such rule).
    :param memory_pushes: which push that rule takes, in training and in ``predict``: ``"best"``
        (default) the best untried push anywhere, ``"shear"`` the best untried boundary-shear push
        (``exploration.ShearPushes``), anywhere where none is left.
    :param memory_grasps: which grasps the memory chooses among, in training and in ``predict``:
        ``"any"`` (default) every untried one, ``"pads"`` those where both open pads land on free
        space (``exploration.PadRoomGrasps``) while any is untried.
    :param next_values: the targets' next-state values (:mod:`sb3_pushgrasp.target_values`): ``"target"``
        (default, SB3's: the target network's max at every draw, cached per frame) or ``"acted"``
        (VPG's stored labels: the online network's max when the transition is first trained on, kept;
        the newest row's maps also choose the next action). ``"acted"`` needs a ``CompactReplayBuffer``
        and no double Q.
    :param overlap_env_step: while the env steps in another process, draw the next batch (the same
        random numbers) and compute the target values of its stored rows on ``max(1, threads - 1)``
        threads; nothing learned changes. One env, one gradient step per step, no double Q, no
        VecNormalize. ``"auto"`` (default): where the env is a ``SubprocVecEnv``.
    Other arguments are SB3 DQN's; ``replay_buffer_class`` defaults to
    :class:`~sb3_pushgrasp.buffers.CompactReplayBuffer` (each observation stored once, compressed)."""

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {**DQN.policy_aliases, "PushGraspPolicy": PushGraspPolicy}
    policy: PushGraspPolicy
    q_net: PushGraspQNetwork
    q_net_target: PushGraspQNetwork

    def __init__(
        self,
        policy: str | type[PushGraspPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-4,
        buffer_size: int = 10_000,
        learning_starts: int = 100,
        batch_size: int = 4,
        tau: float = 1.0,
        gamma: float = 0.6,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        target_update_interval: int = 100,
        exploration_fraction: float = 0.5,
        exploration_initial_eps: float = 0.65,
        exploration_final_eps: float = 0.1,
        max_grad_norm: float = 10.0,
        exploration: str = "object",
        double_q: bool = False,
        loss: str = "huber",
        grasp_symmetry: bool = False,
        train_on_newest: bool = True,
        overlap_env_step: bool | str = "auto",
        grasp_first: int = 0,
        surprise_replay: bool = False,
        training_memory: int | None = None,
        memory_pushes: str = "best",
        memory_grasps: str = "any",
        next_values: str = "target",
        **kwargs: Any,
    ) -> None:
        check_learner_options(exploration, loss, grasp_first, surprise_replay, train_on_newest, overlap_env_step,
                              training_memory, memory_pushes, memory_grasps)
        if next_values not in NEXT_VALUES:
            raise ValueError(f"unknown next_values {next_values!r}; allowed: {', '.join(NEXT_VALUES)}")
        if next_values == "acted" and double_q:
            raise ValueError("next_values='acted' stores one value per transition: it takes no double_q")
        self.next_values, self._stashed_maps = next_values, None
        self._pending_step: tuple[Any, torch.Tensor] | None = None  # next_values="acted": (batch, targets)
        self._defer_gradient_step = False
        self.grasp_first, self.surprise_replay = grasp_first, surprise_replay
        self.training_memory, self._memory = training_memory, cast(TrainingMemory | None, None)
        self.memory_pushes, self.memory_grasps = memory_pushes, memory_grasps
        self._batch_slots: tuple[np.ndarray, np.ndarray] = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self.overlap_env_step = overlap_env_step
        self._drawn_batch: tuple[int, np.ndarray, np.ndarray] | None = None  # (for step, slots, envs)
        self._prefetched: set[int] = set()  # frames whose cached value the next train step first uses
        self.exploration = exploration
        self.double_q, self.loss, self.grasp_symmetry, self.train_on_newest = double_q, loss, grasp_symmetry, train_on_newest
        self.target_values_computed = self.target_values_reused = 0  # next-state values computed, taken from the cache
        self.target_values_prefetched = 0  # of the computed ones, those computed while the env stepped
        self._next_values: dict[int, torch.Tensor] = {}  # frame id -> max Q(s'; theta-), for one target network
        self._next_value_version: tuple[int, ...] | None = None
        self._target_updates = 0  # times the target network's weights were replaced: the next-value cache's key
        if kwargs.get("replay_buffer_class") is None:
            kwargs["replay_buffer_class"] = CompactReplayBuffer  # each observation once, compressed
        super().__init__(
            policy, env, learning_rate=learning_rate, buffer_size=buffer_size, learning_starts=learning_starts,
            batch_size=batch_size, tau=tau, gamma=gamma, train_freq=train_freq, gradient_steps=gradient_steps,
            target_update_interval=target_update_interval, exploration_fraction=exploration_fraction,
            exploration_initial_eps=exploration_initial_eps, exploration_final_eps=exploration_final_eps,
            max_grad_norm=max_grad_norm, **kwargs,
        )

    def _setup_model(self) -> None:
        super()._setup_model()
        for option, wanted in (("surprise_replay", self.surprise_replay), ("next_values='acted'", self.next_values == "acted")):
            if wanted and not isinstance(self.replay_buffer, CompactReplayBuffer):
                raise ValueError(f"{option} needs a CompactReplayBuffer, got {type(self.replay_buffer).__name__}")
        self.q_net_target.refresh_inference_on_notice()  # _on_step reports each target update
        # Saved resolved (a new dict, the caller's is left alone): a loaded model runs as it trained.
        self.policy_kwargs = {**self.policy_kwargs, "precision": self.q_net.precision}
        if self.verbose >= 1:  # once per model built or loaded, as SB3 names the device
            print(f"precision: {self.q_net.precision} ({self.policy.precision_reason})")

    # -- the target network ---------------------------------------------------------------------
    def _on_step(self) -> None:
        """SB3's: the exploration rate, and every ``target_update_interval`` steps the target
        network's update through ``.data``; that update is reported to the target's inference copies
        and clears the next-state values computed with the old weights."""
        updating = (self._n_calls + 1) % max(self.target_update_interval // self.n_envs, 1) == 0
        super()._on_step()
        if updating:
            self._target_network_changed()

    def set_parameters(self, *args: Any, **kwargs: Any) -> None:
        super().set_parameters(*args, **kwargs)
        self._target_network_changed()

    def _target_network_changed(self) -> None:
        self.q_net_target.weights_changed()
        self._target_updates += 1

    # -- learning -------------------------------------------------------------------------------
    @property
    def codec(self) -> ActionCodec:
        """The action layout of the Q-network's output. The env's primitives are the last ``P`` of
        ``("push", "grasp")`` (both, or grasp only): grasp is the last primitive."""
        net = self.q_net
        return ActionCodec(PRIMITIVE_NAMES[-net.num_primitives:], net.num_rotations, net.size, net.size)

    def _sample(self, batch_size: int) -> Any:
        """A training batch: the buffer's uniform draw (SB3's), whose first row is the newest
        transition where ``train_on_newest`` and whose second is VPG's surprising one where
        ``surprise_replay``. The batch drawn ahead for this step while the env stepped
        (:meth:`_prefetch_next_batch`) is used where there is one: the same draw."""
        buffer = self.replay_buffer
        assert buffer is not None
        drawn, self._drawn_batch = self._drawn_batch, None
        newest = (buffer.pos - 1) % buffer.buffer_size
        if not isinstance(buffer, CompactReplayBuffer):  # an SB3 buffer: its own draw
            return sample_newest_first(buffer, batch_size, self._vec_normalize_env, self.train_on_newest)
        if drawn is not None and drawn[0] == self.num_timesteps and len(drawn[1]) == batch_size:
            slots, envs = drawn[1], drawn[2]
        elif not self.train_on_newest:
            return buffer.sample(batch_size, env=self._vec_normalize_env)
        else:
            slots, envs = buffer.draw(batch_size, newest)
        if self.surprise_replay and batch_size > 1:
            surprising = surprising_slot(buffer, self.codec, newest, buffer.size(), int(envs[0]))
            if surprising is not None:
                slots, envs = slots.copy(), envs.copy()
                slots[1], envs[1] = surprising, envs[0]
        self._batch_slots = (slots, envs)
        return buffer.samples_at(slots, envs, env=self._vec_normalize_env)

    def _current(self, observations: dict[str, torch.Tensor], actions: torch.Tensor) -> torch.Tensor:
        """Q of the executed actions ``(B,)``, computing only their primitive and rotation."""
        primitive, rotation, pixel = self.codec.split(actions)
        maps = self.q_net.q_values_at(observations, primitive, rotation).flatten(1)
        return maps.gather(1, pixel[:, None]).reshape(-1)

    def _loss(self, current: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        return F.smooth_l1_loss(current, target) if self.loss == "huber" else F.mse_loss(current, target)

    def _symmetric_grasps(self, replay_data: Any, target: torch.Tensor) -> tuple[dict, torch.Tensor, torch.Tensor] | None:
        """Grasps of the batch at the opposite rotation (same pixel, same target), or None."""
        primitive, rotation, pixel = self.codec.split(replay_data.actions.reshape(-1).long())
        codec = self.codec
        chosen = torch.nonzero(primitive == codec.primitive_index("grasp"), as_tuple=True)[0]
        if self.q_net.num_rotations % 2 or len(chosen) == 0:
            return None
        net = self.q_net
        opposite = (rotation[chosen] + net.num_rotations // 2) % net.num_rotations
        actions = codec.join(primitive[chosen], opposite, pixel[chosen])
        observations = {key: value[chosen] for key, value in replay_data.observations.items()}
        return observations, actions, target[chosen]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self._apply_pending_step()
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            replay_data = self._sample(batch_size)
            target = self._targets(replay_data)
            if self._defer_gradient_step:  # run while the env steps (_during_env_step)
                self._pending_step = (replay_data, target)
            else:
                losses.append(self._gradient_step(replay_data, target))
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if losses:
            self.logger.record("train/loss", float(np.mean(losses)))
        looked_up = self.target_values_computed + self.target_values_reused
        if looked_up:
            self.logger.record("train/target_values_reused", self.target_values_reused / looked_up)

    def _gradient_step(self, replay_data: Any, target: torch.Tensor) -> float:
        """One SGD step on a batch and its targets ``(B,)``, in training mode; returns the loss."""
        was_training = self.policy.training
        self.policy.set_training_mode(True)
        actions = replay_data.actions.reshape(-1).long()
        current = self._current(replay_data.observations, actions)
        loss = self._loss(current, target)
        if self.surprise_replay:  # each slot's |TD error| (sb3_pushgrasp.surprise)
            surprise = (current - target).abs().detach().cpu().numpy()
            cast(CompactReplayBuffer, self.replay_buffer).surprise[self._batch_slots] = surprise
        if self.grasp_symmetry:
            mirrored = self._symmetric_grasps(replay_data, target)
            if mirrored is not None:
                loss = loss + self._loss(self._current(mirrored[0], mirrored[1]), mirrored[2])
        self.policy.optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
        self.policy.optimizer.step()
        self.policy.set_training_mode(was_training)
        return loss.item()

    def _apply_pending_step(self) -> None:
        """The deferred gradient step, if one waits (before anything reads the weights it changes)."""
        pending, self._pending_step = self._pending_step, None
        if pending is not None:
            self.logger.record("train/loss", self._gradient_step(*pending))

    def learn(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().learn(*args, **kwargs)
        finally:
            self._apply_pending_step()
            self._defer_gradient_step = False

    def save(self, *args: Any, **kwargs: Any) -> None:
        self._apply_pending_step()
        super().save(*args, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_next_values", "_next_value_version", "_drawn_batch", "_prefetched",
                "_batch_slots", "_stashed_maps", "_pending_step", "_defer_gradient_step"]

    # -- acting ---------------------------------------------------------------------------------
    def _explore(self, observation: dict[str, np.ndarray], explore: np.ndarray) -> np.ndarray:
        """Actions for a batch; rows where ``explore`` is True follow the exploration rule."""
        net = self.q_net
        obs_tensor = cast(dict[str, torch.Tensor], self.policy.obs_to_tensor(observation)[0])
        batch, codec, per_primitive = len(explore), self.codec, self.codec.num_rotations * self.codec.pixels
        heights = np.asarray(observation["height"]).reshape(batch, codec.height, codec.width)
        if self.training_memory is not None:
            shape = (net.num_primitives, codec.num_rotations, codec.height, codec.width)
            self._memory = self._memory or TrainingMemory(shape, self.training_memory, heightmap_resolution(self.env),
                                                          *self._memory_candidates())
            self._memory.observe(heights, observation["color"])  # the memory reads it where its pushes need it
        if self.exploration in ("object", *PUSH_RULES):
            actions = self._greedy(obs_tensor, observation) if not explore.all() else np.zeros(batch, dtype=np.int64)
            resolution = heightmap_resolution(self.env) if self.exploration != "object" and explore.any() else None
            colors = observation["color"] if self.exploration in COLOR_RULES else [None] * batch
            for b in np.nonzero(explore)[0]:
                actions[b] = explore_at_objects(heights[b], codec, self._explored_primitive, self.exploration,
                                                resolution, colors[b])
            return actions if self._memory is None else self._memory.acted(actions)
        q = self._q_now(obs_tensor, observation).view(batch, net.num_primitives, per_primitive).cpu().numpy()
        actions = self._best(q)
        for b in np.nonzero(explore)[0]:
            primitive = self._explored_primitive()
            actions[b] = primitive * per_primitive + int(q[b, primitive].argmax())
        return actions if self._memory is None else self._memory.acted(actions)

    def _memory_candidates(self) -> tuple[Any, Any]:
        """The failure memory's push and grasp candidates by ``memory_pushes`` and ``memory_grasps``
        (``exploration.memory_candidates``; models saved before an option: ``"best"``, ``"any"``)."""
        return memory_candidates(getattr(self, "memory_pushes", "best"), getattr(self, "memory_grasps", "any"),
                                 self.q_net.num_rotations, heightmap_resolution(self.env))

    def _grasps_only(self) -> bool:
        return self.num_timesteps < self.grasp_first

    def _explored_primitive(self) -> int:
        """The primitive of an exploring action: at random, or grasp (the last) while grasps come first."""
        return self.q_net.num_primitives - 1 if self._grasps_only() else int(np.random.randint(self.q_net.num_primitives))

    def _best(self, q: np.ndarray) -> np.ndarray:
        """Greedy flat actions from Q ``(B, P, R * S * S)``: over every primitive (through the training
        memory where there is one), or over grasps only."""
        if not self._grasps_only():
            return q.reshape(len(q), -1).argmax(axis=1) if self._memory is None else self._memory.choose(q)
        return (q.shape[1] - 1) * q.shape[2] + q[:, -1].argmax(axis=1)

    def _q_now(self, obs_tensor: dict[str, torch.Tensor], observation: dict[str, np.ndarray]) -> torch.Tensor:
        """Q ``(B, A)`` of ``observation``: those the train step just computed for it (``next_values="acted"``), else now."""
        q = self._take_stashed_maps(observation)
        if q is None:
            self._apply_pending_step()  # the weights as without the overlap
            with torch.no_grad():
                q = self.q_net(obs_tensor)
        return q

    def _greedy(self, obs_tensor: dict[str, torch.Tensor], observation: dict[str, np.ndarray]) -> np.ndarray:
        q = self._q_now(obs_tensor, observation)
        return self._best(q.view(len(q), self.q_net.num_primitives, -1).cpu().numpy())

    def predict(self, observation: np.ndarray | dict[str, np.ndarray], state: tuple[np.ndarray, ...] | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = False,
                ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy with ``deterministic``, the failure memory (and the push rule of ``training_memory``) riding in
        ``state`` (pass back what it returns, :func:`~sb3_pushgrasp.failure_memory.predict_with_memory`); else
        eps-greedy by the exploration rule."""
        if deterministic:
            return predict_with_memory(self.policy, observation, state, episode_start, heightmap_resolution(self.env),
                                       self.training_memory or None,  # the push rule it trained with, if any
                                       *self._memory_candidates())
        if self.exploration == "uniform":
            return super().predict(observation, state, episode_start, deterministic)
        assert isinstance(observation, dict)
        vectorized = self.policy.is_vectorized_observation(observation)
        batched = observation if vectorized else {k: np.asarray(v)[None] for k, v in observation.items()}
        batch = len(next(iter(batched.values())))
        explore = np.random.rand(batch) < self.exploration_rate
        actions = self._explore(batched, explore)
        return (actions if vectorized else actions[0]), state

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        if self.num_timesteps >= learning_starts or self.exploration == "uniform":
            return super()._sample_action(learning_starts, action_noise, n_envs)
        assert self._last_obs is not None and isinstance(self._last_obs, dict)
        actions = self._explore(self._last_obs, np.ones(n_envs, dtype=bool))  # warm-up: always explore
        return actions, actions
