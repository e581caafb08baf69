"""The evaluation protocol's greedy actor: a frozen Q-policy that does not repeat what changed nothing.

:class:`GreedyActor` applies the failure memory (:mod:`sb3_pushgrasp.failure_memory`: while the
scene stays unchanged, the actions tried in it are masked with their neighbourhoods) to any model
with a ``PushGraspPolicy``; every evaluation of the project (``evaluate``, ``sweep``,
``generalization``, ``record``) acts through it, for every method alike (docs/design.md §9).
``PushGraspDQN.predict(..., deterministic=True)`` carries the same memory in its state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_pushgrasp.exploration import memory_candidates
from sb3_pushgrasp.failure_memory import NEIGHBOUR_RADIUS, NEIGHBOUR_ROTATIONS, FailureMemory
from sb3_pushgrasp.learner_options import check_memory_pushes

__all__ = ["NEIGHBOUR_RADIUS", "NEIGHBOUR_ROTATIONS", "FailureMemory", "GreedyActor"]


class GreedyActor:
    """A model's greedy action per observation, with a :class:`FailureMemory` unless ``memory=False``
    (then exactly ``model.predict(obs, deterministic=True)``). Call :meth:`reset` at every episode start.

    :param model: an SB3 model whose policy has ``q_maps`` (``PushGraspPolicy``).
    :param env: the :class:`~sb3_pushgrasp.envs.PushGraspEnv` it acts in, wrapped or not: its
        heightmap grid sizes the neighbourhood.
    :param push_after: the memory's ``push_after``; None (the protocol): the push rule the model
        trained with (``PushGraspDQN(training_memory=N)``), else off.
    :param pushes: which push that rule takes, ``"best"`` or ``"shear"`` (``PushGraspDQN``'s
        ``memory_pushes``); None (the protocol): the model's, else ``"best"``.
    :param grasps: which grasps the memory chooses among, ``"any"`` or ``"pads"`` (``PushGraspDQN``'s
        ``memory_grasps``); None (the protocol): the model's, else ``"any"``.
    """

    def __init__(self, model: Any, env: Any, memory: bool = True, push_after: int | None = None,
                 pushes: str | None = None, grasps: str | None = None) -> None:
        self.model = model
        self.memory: FailureMemory | None = None
        push_after = push_after if push_after is not None else getattr(model, "training_memory", None) or None
        self.pushes = pushes if pushes is not None else getattr(model, "memory_pushes", "best")
        self.grasps = grasps if grasps is not None else getattr(model, "memory_grasps", "any")
        check_memory_pushes(self.pushes, self.grasps)
        if memory:
            grid, net = env.unwrapped.world.grid, model.policy.q_net
            candidates = memory_candidates(self.pushes, self.grasps, net.num_rotations, grid.resolution)
            self.memory = FailureMemory((net.num_primitives, net.num_rotations, grid.size, grid.size), grid.resolution,
                                        push_after, *candidates)

    def reset(self) -> None:
        if self.memory is not None:
            self.memory.reset()

    def __call__(self, observation: dict[str, np.ndarray]) -> int:
        if self.memory is None:
            action, _ = self.model.predict(observation, deterministic=True)  # no state: the plain argmax
            return int(action)
        return self.memory.choose(self.model.policy.q_maps(observation), observation["height"], observation["color"])
