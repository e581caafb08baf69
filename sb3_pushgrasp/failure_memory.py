"""The failure memory: a frozen Q-policy that does not repeat what changed nothing.

A greedy policy whose weights no longer change sees the same height map after an action that
changed nothing (a grasp whose fingers met a neighbour, a push into a wall) and so picks the same
action again, until the env truncates the episode after ``max_no_change`` such actions. VPG, which
the paper builds on, avoids that by learning online after every test action; a real controller
remembers what it just tried. The memory keeps, while the scene stays unchanged, the actions
tried in it and masks each, with its neighbourhood (the same primitive, rotations within
±``NEIGHBOUR_ROTATIONS``, pixels within ``NEIGHBOUR_RADIUS``), before the argmax; a change clears
it; where everything is masked the plain argmax acts. "Changed" is the env's criterion
(:mod:`sb3_pushgrasp.vision.change`, docs/design.md §6).

With ``push_after`` (opt-in; None, the protocol's default, leaves it off), a scene that refused
that many grasps in a row without changing gets the best push not yet tried instead of another
grasp: a controller that failed to close on the same group twice moves it. With
``push_candidates`` (a function of the height and colour maps, such as the boundary-shear pushes
of :class:`sb3_pushgrasp.exploration.ShearPushes`) that push is the best untried one among
the candidates, the best untried push anywhere where none is left. With ``grasp_candidates`` (a
function of the height map, such as :class:`sb3_pushgrasp.exploration.PadRoomGrasps`: the pairs
where both open pads land on free space) a grasp is chosen only among the untried candidates while
there are any, as a grasp planner checks the open gripper against the scene before it scores grasps.

Its state is four arrays with one row per env (:data:`MemoryState`), so it rides in SB3's
``predict(observation, state, episode_start, deterministic=True)`` as a recurrent policy's hidden
state does: ``PushGraspDQN.predict`` acts through :func:`predict_with_memory`, and the evaluation
protocol (:class:`~sb3_pushgrasp.experiments.failure_memory.GreedyActor`) through the same
:class:`FailureMemory`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from sb3_pushgrasp.vision.change import change_threshold_pixels, changed_pixels
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS

__all__ = ["NEIGHBOUR_RADIUS", "NEIGHBOUR_ROTATIONS", "FailureMemory", "GraspCandidates", "MemoryState",
           "PushCandidates", "TrainingMemory", "predict_with_memory"]

NEIGHBOUR_ROTATIONS = 1  # rotation steps either side of a tried action that are masked with it
NEIGHBOUR_RADIUS = 0.02  # metres: pixels this close to a tried action's pixel are masked with it

# Per env b: masked[b] (P, R, S, S) bool, the actions masked; last_height[b] (S, S) float32 metres,
# the height map the last action was chosen on; last_action[b] int64, that action (-1: none yet);
# refused[b] int64, the grasps in a row that changed nothing since the scene last changed.
MemoryState = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# (height (S, S) metres, colour (3, S, S) uint8) -> flat indices into the push maps (R * S * S).
PushCandidates = Callable[[np.ndarray, np.ndarray], np.ndarray]
# height (S, S) metres -> (R, S, S) bool: the grasps that may be chosen.
GraspCandidates = Callable[[np.ndarray], np.ndarray]


class FailureMemory:
    """Masks, per env and episode, the actions tried since the scene last changed.

    :param shape: the Q maps' ``(P, R, S, S)`` (primitives, rotations, heightmap pixels per side).
    :param resolution: metres per heightmap pixel (default: the default workspace's width / S).
    :param push_after: after this many refused grasps in a row in an unchanged scene, the best
        untried push (primitive 0 of ``("push", "grasp")``); None: off. Needs both primitives.
    :param push_candidates: where given, that push is the best untried one among these candidates
        of the scene (then :meth:`choose` needs the colour map).
    :param grasp_candidates: where given, grasps only among these candidates of the scene while any
        is untried (every untried grasp where none is).
    """

    def __init__(self, shape: tuple[int, ...], resolution: float | None = None, push_after: int | None = None,
                 push_candidates: PushCandidates | None = None, grasp_candidates: GraspCandidates | None = None) -> None:
        if len(shape) != 4 or shape[2] != shape[3] or min(shape) < 1:
            raise ValueError(f"shape must be the Q maps' (P, R, S, S), got {shape!r}")
        if push_after is not None and (push_after < 1 or shape[0] != 2):
            raise ValueError(f"push_after must be None or >= 1 with push and grasp maps (P = 2), got {push_after!r} "
                             f"with P = {shape[0]}")
        self.push_after, self.push_candidates, self.grasp_candidates = push_after, push_candidates, grasp_candidates
        resolution = (DEFAULT_BOUNDS.x[1] - DEFAULT_BOUNDS.x[0]) / shape[2] if resolution is None else resolution
        if not resolution > 0:
            raise ValueError(f"resolution must be positive metres per pixel, got {resolution!r}")
        self.shape = tuple(int(n) for n in shape)
        self.change_pixels = change_threshold_pixels(self.shape[2])
        radius = int(NEIGHBOUR_RADIUS / resolution)
        rows, cols = np.mgrid[-radius:radius + 1, -radius:radius + 1]
        inside = rows ** 2 + cols ** 2 <= (NEIGHBOUR_RADIUS / resolution) ** 2
        self._disc = (rows[inside], cols[inside])
        self.state = self.initial_state(1)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickle (a model's training memory); one saved before ``push_candidates`` or
        ``grasp_candidates`` existed has none."""
        self.__dict__.update({"push_candidates": None, "grasp_candidates": None, **state})

    # -- one env (the evaluation protocol) ----------------------------------------------------------
    @property
    def masked(self) -> np.ndarray:
        """The actions masked now, ``(P, R, S, S)`` bool."""
        return self.state[0][0]

    def reset(self) -> None:
        """A new episode: nothing tried yet."""
        self.state = self.initial_state(1)

    def choose(self, q: np.ndarray, height: np.ndarray, color: np.ndarray | None = None) -> int:
        """The flat action of the highest Q not masked (the highest of all where all are).

        :param q: Q maps ``(P, R, S, S)``.
        :param height: the observation's height map ``(S, S)`` or ``(1, S, S)``, metres.
        :param color: its colour map ``(3, S, S)``: needed with ``push_candidates``.
        """
        colors = None if color is None else np.asarray(color)[None]
        actions, self.state = self.choose_batch(np.asarray(q)[None], np.asarray(height)[None], self.state,
                                                color=colors)
        return int(actions[0])

    # -- a batch of envs (predict's state) ------------------------------------------------------------
    def _layout(self, envs: int) -> list[tuple[tuple[int, ...], np.dtype]]:
        """Shape and dtype of each :data:`MemoryState` array for ``envs`` envs."""
        return [((envs, *self.shape), np.dtype(bool)), ((envs, *self.shape[2:]), np.dtype(np.float32)),
                ((envs,), np.dtype(np.int64)), ((envs,), np.dtype(np.int64))]

    def initial_state(self, envs: int) -> MemoryState:
        """Nothing tried yet, for ``envs`` envs."""
        masked, last_height, last_action, refused = (np.zeros(shape, dtype) for shape, dtype in self._layout(envs))
        last_action[:] = -1
        return masked, last_height, last_action, refused

    def check_state(self, state: Any, envs: int) -> MemoryState:
        """``state`` as :data:`MemoryState` for ``envs`` envs; ``ValueError`` where it is not what predict returned."""
        layout = self._layout(envs)
        fits = (isinstance(state, tuple) and len(state) == len(layout)
                and all(isinstance(a, np.ndarray) and (a.shape, a.dtype) == expected
                        for a, expected in zip(state, layout, strict=True)))
        if not fits:
            shapes = [(shape, str(dtype)) for shape, dtype in layout]
            raise ValueError(f"state must be None or the state predict returned for {envs} env(s): arrays "
                             f"{shapes}; got {type(state).__name__}")
        return state

    def choose_batch(self, q: np.ndarray, height: np.ndarray, state: MemoryState,
                     episode_start: np.ndarray | None = None,
                     color: np.ndarray | None = None) -> tuple[np.ndarray, MemoryState]:
        """One action per env and the new state (``state`` is not changed).

        :param q: Q maps ``(B, P, R, S, S)``.
        :param height: height maps ``(B, S, S)`` or ``(B, 1, S, S)``, metres.
        :param episode_start: ``(B,)`` bool, where an episode began: that env's memory starts empty.
        :param color: colour maps ``(B, 3, S, S)``: needed with ``push_candidates``.
        """
        envs = len(q)
        masked, last_height, last_action, refused = (a.copy() for a in self.check_state(state, envs))
        q = np.asarray(q).reshape(envs, *self.shape)
        height = np.asarray(height, dtype=np.float32).reshape(envs, *self.shape[2:])
        starts = np.zeros(envs, dtype=bool) if episode_start is None else np.asarray(episode_start, bool).reshape(envs)
        for env in np.nonzero(starts)[0]:
            masked[env], last_action[env], refused[env] = False, -1, 0
        self._observe_all((masked, last_height, last_action, refused), height)
        actions = self._best_all(q, masked, refused, height, color)
        return actions, (masked, height.copy(), actions.copy(), refused)

    def _observe_all(self, state: MemoryState, height: np.ndarray) -> None:
        """:meth:`_observe` for every env of ``state`` (changed in place) against ``height`` ``(B, S, S)``."""
        masked, last_height, last_action, refused = state
        for env in range(len(height)):
            refused[env] = self._observe(masked[env], last_height[env], int(last_action[env]), height[env],
                                         int(refused[env]))

    def _best_all(self, q: np.ndarray, masked: np.ndarray, refused: np.ndarray, height: np.ndarray,
                  color: np.ndarray | None) -> np.ndarray:
        """:meth:`_best` for every env: ``(B,)`` flat actions from ``q`` ``(B, P, R, S, S)``."""
        if self.push_candidates is not None and color is None:
            raise ValueError("a FailureMemory with push_candidates needs the observation's colour map")
        scenes = [(height[env], None if color is None else np.asarray(color[env])) for env in range(len(q))]
        return np.array([self._best(q[env], masked[env], int(refused[env]), scenes[env]) for env in range(len(q))],
                        dtype=np.int64)

    def _best(self, q: np.ndarray, masked: np.ndarray, refused: int,
              scene: tuple[np.ndarray, np.ndarray | None]) -> int:
        """The highest Q not masked (of all where all are), over pushes only once ``push_after`` grasps
        were refused: the best untried candidate push of ``scene`` (height, colour) where there are
        candidates; grasps only among the untried grasp candidates where any is left."""
        if self.push_after is not None and refused >= self.push_after and not masked[0].all():
            if self.push_candidates is not None:
                candidates = np.asarray(self.push_candidates(*scene), dtype=np.int64)
                untried = candidates[~masked[0].reshape(-1)[candidates]]
                if len(untried):
                    return int(untried[q[0].reshape(-1)[untried].argmax()])  # push maps come first
            return int(np.where(masked[0], -np.inf, q[0]).argmax())
        if masked.all():
            return int(q.argmax())
        return int(np.where(masked | self._not_candidate_grasps(masked, scene[0]), -np.inf, q).argmax())

    def _not_candidate_grasps(self, masked: np.ndarray, height: np.ndarray) -> np.ndarray | bool:
        """``(P, R, S, S)`` bool: the untried grasps that are not candidates, where an untried candidate
        is left (False: no grasp ruled out)."""
        if self.grasp_candidates is None:
            return False
        candidates = np.asarray(self.grasp_candidates(height), dtype=bool)
        open_grasps = candidates & ~masked[-1]
        if not open_grasps.any():
            return False
        ruled_out = np.zeros_like(masked)
        ruled_out[-1] = ~candidates
        return ruled_out

    def _observe(self, masked: np.ndarray, last_height: np.ndarray, last_action: int, height: np.ndarray,
                 refused: int) -> int:
        """Mask the last action if the scene did not change since it, else forget every mask; returns
        the refused grasps in a row now."""
        if last_action < 0:
            return 0
        if changed_pixels(last_height, height) > self.change_pixels:
            masked[:] = False
            return 0
        self._mask_around(masked, last_action)
        is_grasp = np.unravel_index(last_action, self.shape)[0] == self.shape[0] - 1
        return refused + 1 if is_grasp else refused

    def _mask_around(self, masked: np.ndarray, action: int) -> None:
        primitive, rotation, row, col = np.unravel_index(action, self.shape)
        rotations = self.shape[1]
        size = self.shape[2]
        rows, cols = row + self._disc[0], col + self._disc[1]
        inside = (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
        for step in range(-NEIGHBOUR_ROTATIONS, NEIGHBOUR_ROTATIONS + 1):
            masked[primitive, (rotation + step) % rotations, rows[inside], cols[inside]] = True


def predict_with_memory(policy: Any, observation: dict[str, np.ndarray], state: MemoryState | None,
                        episode_start: np.ndarray | None, resolution: float | None = None,
                        push_after: int | None = None, push_candidates: PushCandidates | None = None,
                        grasp_candidates: GraspCandidates | None = None) -> tuple[np.ndarray, MemoryState]:
    """SB3's deterministic ``predict`` for a policy with ``q_maps`` (``PushGraspPolicy``), the failure
    memory riding in ``state``: ``(actions, state)``, one action per env (a scalar array for one
    observation without a batch axis). ``state`` None: nothing tried yet (then the action is the
    plain argmax); pass back what it returned, with ``episode_start`` where an episode began.
    ``push_after``, ``push_candidates``, ``grasp_candidates``: :class:`FailureMemory`'s (a model
    trained with ``training_memory`` passes its own)."""
    vectorized = policy.is_vectorized_observation(observation)
    batch = observation if vectorized else {key: np.asarray(value)[None] for key, value in observation.items()}
    q = policy.q_maps(batch)
    memory = FailureMemory(q.shape[1:], resolution, push_after, push_candidates, grasp_candidates)
    state = memory.initial_state(len(q)) if state is None else state
    actions, state = memory.choose_batch(q, batch["height"], state, episode_start, batch.get("color"))
    return (actions if vectorized else actions[0]), state


class TrainingMemory:
    """The failure memory in a training loop (``PushGraspDQN(training_memory=N)``): each step it
    observes the new height maps (:meth:`observe`: masking the last action where the scene did not change),
    the greedy rows choose through it (:meth:`choose`), and it remembers whichever action acted,
    greedy or exploring (:meth:`acted`). A new episode's scene counts as changed, so its masks start empty.

    :param shape: the Q maps' ``(P, R, S, S)``.
    :param push_after: :class:`FailureMemory`'s; None (or 0): none.
    :param resolution: metres per heightmap pixel (None: the default workspace's).
    :param push_candidates: :class:`FailureMemory`'s.
    :param grasp_candidates: :class:`FailureMemory`'s.
    """

    def __init__(self, shape: tuple[int, ...], push_after: int | None, resolution: float | None = None,
                 push_candidates: PushCandidates | None = None, grasp_candidates: GraspCandidates | None = None) -> None:
        self.memory = FailureMemory(shape, resolution, push_after or None, push_candidates, grasp_candidates)
        self.state: MemoryState = self.memory.initial_state(1)
        self.color: np.ndarray | None = None

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickle; one saved before colour maps were kept has none."""
        self.__dict__.update({"color": None, **state})

    def observe(self, height: np.ndarray, color: np.ndarray | None = None) -> None:
        """The height maps ``(B, S, S)`` (or ``(B, 1, S, S)``, metres) the next actions are chosen on,
        and their colour maps ``(B, 3, S, S)`` (needed with ``push_candidates``)."""
        height = np.asarray(height, dtype=np.float32).reshape(-1, *self.memory.shape[2:])
        if len(self.state[0]) != len(height):
            self.state = self.memory.initial_state(len(height))
        self.memory._observe_all(self.state, height)
        self.state[1][:] = height
        self.color = None if color is None else np.asarray(color)

    def choose(self, q: np.ndarray) -> np.ndarray:
        """Greedy actions ``(B,)`` from Q maps ``(B, P, R, S, S)``: the highest not masked."""
        return self.memory._best_all(np.asarray(q).reshape(-1, *self.memory.shape), self.state[0], self.state[3],
                                     self.state[1], self.color)

    def acted(self, actions: np.ndarray) -> np.ndarray:
        """Remember ``actions`` ``(B,)`` as taken on the height maps last observed; returns them."""
        self.state[2][:] = np.asarray(actions, dtype=np.int64).reshape(-1)
        return actions
