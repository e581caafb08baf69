"""The evaluation protocol's greedy actor: a frozen Q-policy that does not repeat what changed nothing.

A greedy policy whose weights no longer change sees the same height map after an action that
changed nothing (a grasp whose fingers met a neighbour, a push into a wall) and so picks the same
action again, until the env truncates the episode after ``max_no_change`` such actions. VPG, which
the paper builds on, avoids that by learning online after every test action; a real controller
remembers what it just tried. :class:`FailureMemory` is that memory: while the scene stays
unchanged it keeps the actions tried in it and masks each, with its neighbourhood (the same
primitive, rotations within ±``NEIGHBOUR_ROTATIONS``, pixels within ``NEIGHBOUR_RADIUS``), before
the argmax; a change clears it. "Changed" is the env's criterion (docs/design.md §6): more than
``change_threshold_pixels(S)`` pixels whose height moved by more than 1 cm (``changed_pixels``).

:class:`GreedyActor` applies it to any model with a ``PushGraspPolicy``; every evaluation of the
project (``evaluate``, ``sweep``, ``generalization``, ``record``) acts through it, for every method
alike (docs/design.md §9).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_pushgrasp.envs.push_grasp_env import change_threshold_pixels, changed_pixels

__all__ = ["NEIGHBOUR_RADIUS", "NEIGHBOUR_ROTATIONS", "FailureMemory", "GreedyActor"]

NEIGHBOUR_ROTATIONS = 1  # rotation steps either side of a tried action that are masked with it
NEIGHBOUR_RADIUS = 0.02  # metres: pixels this close to a tried action's pixel are masked with it


class FailureMemory:
    """Masks, for one episode, the actions tried since the scene last changed.

    :param shape: the Q maps' ``(P, R, S, S)`` (primitives, rotations, heightmap pixels per side).
    :param resolution: metres per heightmap pixel.
    """

    def __init__(self, shape: tuple[int, int, int, int], resolution: float) -> None:
        if len(shape) != 4 or shape[2] != shape[3] or min(shape) < 1:
            raise ValueError(f"shape must be the Q maps' (P, R, S, S), got {shape!r}")
        if not resolution > 0:
            raise ValueError(f"resolution must be positive metres per pixel, got {resolution!r}")
        self.shape = tuple(int(n) for n in shape)
        self.change_pixels = change_threshold_pixels(self.shape[2])
        radius = int(NEIGHBOUR_RADIUS / resolution)
        rows, cols = np.mgrid[-radius:radius + 1, -radius:radius + 1]
        inside = rows ** 2 + cols ** 2 <= (NEIGHBOUR_RADIUS / resolution) ** 2
        self._disc = (rows[inside], cols[inside])
        self.masked = np.zeros(self.shape, dtype=bool)
        self._last_height: np.ndarray | None = None
        self._last_action: int | None = None

    def reset(self) -> None:
        """A new episode: nothing tried yet."""
        self.masked[:] = False
        self._last_height, self._last_action = None, None

    def choose(self, q: np.ndarray, height: np.ndarray) -> int:
        """The flat action of the highest Q not masked (the highest of all where all are).

        :param q: Q maps ``(P, R, S, S)``.
        :param height: the observation's height map ``(S, S)`` or ``(1, S, S)``, metres.
        """
        height = np.asarray(height, dtype=np.float32).reshape(self.shape[2:])
        self._observe(height)
        q = np.asarray(q).reshape(self.shape)
        free = np.where(self.masked, -np.inf, q)
        action = int(free.argmax()) if not self.masked.all() else int(q.argmax())
        self._last_height, self._last_action = height, action
        return action

    def _observe(self, height: np.ndarray) -> None:
        """Mask the last action if the scene did not change since it, else forget every mask."""
        if self._last_height is None or self._last_action is None:
            return
        if changed_pixels(self._last_height, height) > self.change_pixels:
            self.masked[:] = False
        else:
            self._mask_around(self._last_action)

    def _mask_around(self, action: int) -> None:
        primitive, rotation, row, col = np.unravel_index(action, self.shape)
        rotations = self.shape[1]
        size = self.shape[2]
        rows, cols = row + self._disc[0], col + self._disc[1]
        inside = (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
        for step in range(-NEIGHBOUR_ROTATIONS, NEIGHBOUR_ROTATIONS + 1):
            self.masked[primitive, (rotation + step) % rotations, rows[inside], cols[inside]] = True


class GreedyActor:
    """A model's greedy action per observation, with a :class:`FailureMemory` unless ``memory=False``
    (then exactly ``model.predict(obs, deterministic=True)``). Call :meth:`reset` at every episode start.

    :param model: an SB3 model whose policy has ``q_maps`` (``PushGraspPolicy``).
    :param env: the :class:`~sb3_pushgrasp.envs.PushGraspEnv` it acts in, wrapped or not: its
        heightmap grid sizes the neighbourhood.
    """

    def __init__(self, model: Any, env: Any, memory: bool = True) -> None:
        self.model = model
        self.memory: FailureMemory | None = None
        if memory:
            grid, net = env.unwrapped.world.grid, model.policy.q_net
            self.memory = FailureMemory((net.num_primitives, net.num_rotations, grid.size, grid.size), grid.resolution)

    def reset(self) -> None:
        if self.memory is not None:
            self.memory.reset()

    def __call__(self, observation: dict[str, np.ndarray]) -> int:
        if self.memory is None:
            action, _ = self.model.predict(observation, deterministic=True)
            return int(action)
        return self.memory.choose(self.model.policy.q_maps(observation), observation["height"])
