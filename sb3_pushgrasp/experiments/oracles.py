"""Scripted oracles that prove what a scene needs (docs/design.md §4b): searches over the env's own
actions, played through its physics, that know nothing a camera could not see but the scene file.

- :func:`grasp_only_search`: grasping alone. Every rotation at every other height-map pixel over an
  object whose open pads a lenient reading of the height map leaves room for (:func:`grasp_candidates`);
  each grasp that holds opens a branch (one per object first grasped at a state), searched depth
  first for an order that clears the table.
- :func:`push_grasp_search`: the first :data:`GRASPS_PER_STATE` of those grasps (it proves that a way
  exists, so it need not try all); where none holds, pushes that start on the table beside an object
  and go towards it, the ones that leave the most graspable pairs searched first, up to
  :data:`MAX_PUSHES_IN_A_ROW` before a grasp must hold.

Every state a search goes on from is replayed from the scene spec (the physics is deterministic: a
spec and actions give the same table bit for bit), and saved (``PushGraspEnv.save_state``); the tries
from it start from that saved world restored, which is cheaper than a replay but not the replayed
world bit for bit (a try after another can end some millimetres apart). So a try that held, or a push
worth following, is replayed before the search goes on, and goes on only where the replay agrees; the
best plan is replayed once more at the end (``OracleEpisode.diverged`` where that disagrees). A
grasp that removed a body, or a fall, leaves no saved state that fits: the next try replays.
A search stops after ``budget`` simulated actions (tries and replays).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import distance_transform_edt

from sb3_pushgrasp.envs.push_grasp_env import EnvState, PushGraspEnv
from sb3_pushgrasp.sim.scene_spec import SceneSpec
from sb3_pushgrasp.vision.graspability import graspable_pairs
from sb3_pushgrasp.vision.heightmap import OCCUPIED_HEIGHT

__all__ = ["LENIENT_PAD", "MAX_PUSHES_IN_A_ROW", "OracleEpisode", "grasp_only_search", "push_grasp_search"]

LENIENT_PAD = (0.008, 0.015)  # metres: pads thinner and narrower than the hand's, so no grasp that could hold is left out
MIDDLE_PAD = (0.011, 0.018)  # metres: between the two, to rank the candidates the strict pads refuse
PUSH_START = (0.012, 0.036)  # metres from the nearest object where a tried push starts
GRASP_STRIDE = 2  # pixels between tried grasp pixels
PUSH_START_STRIDE = 3  # pixels between tried push starts
PUSHES_TO_FOLLOW = 3  # pushes searched further at a state, the best by graspable pairs first
MAX_PUSHES_IN_A_ROW = 3
GRASPS_PER_STATE = 24  # grasps the push-and-grasp search tries at a state before it pushes


@dataclass
class OracleEpisode:
    """What a search found for one scene.

    :param cleared: an order of actions that grasps every object was found.
    :param actions: the flat env actions of the best plan found (the most objects grasped).
    :param grasped: objects that plan grasps; ``objects``: objects placed.
    :param pushes: pushes in that plan.
    :param simulated: actions the search played (its cost).
    :param exhausted: the search ended before its budget ran out (False: it ran out, so a table it
        did not clear is not shown unclearable).
    :param diverged: the search's replayed states cleared the table but the plan, replayed once more
        from the spec, did not: the physics was not deterministic (``cleared`` and ``grasped`` are
        that last replay's).
    """

    cleared: bool = False
    actions: list[int] = field(default_factory=list)
    grasped: int = 0
    objects: int = 0
    pushes: int = 0
    simulated: int = 0
    exhausted: bool = True
    diverged: bool = False


class _World:
    """Brings ``env`` to the state a list of actions reaches from ``spec`` (module docstring): replayed
    (exact), or restored from the saved exact state (cheaper, for tries). Counts what it simulates."""

    def __init__(self, env: PushGraspEnv, spec: SceneSpec, budget: int) -> None:
        self.env, self.spec, self.budget, self.simulated = env, spec, budget, 0
        self._here: tuple[int, ...] | None = None
        self._exact = False  # the env got where it is by a reset and steps, with no restore between
        self._now: tuple[dict, dict] = ({}, {})
        self._saved: dict[tuple[int, ...], EnvState] = {}

    @property
    def spent(self) -> bool:
        return self.simulated >= self.budget

    def at(self, actions: list[int], exact: bool = False) -> tuple[dict, dict]:
        """The observation and info after ``actions`` (the reset's info for none), the env there:
        replayed where ``exact``, else restored where a saved state fits."""
        key = tuple(actions)
        if key == self._here and (self._exact or not exact):
            if self._exact and key not in self._saved:
                self._saved[key] = self.env.save_state()  # for the tries that follow
            return self._now
        saved = None if exact else self._saved.get(key)
        try:
            if saved is None:
                return self.replay(actions)
            self._now, self._here, self._exact = self.env.restore_state(saved), key, False
        except ValueError:  # bodies left the table since it was saved
            return self.replay(actions)
        return self._now

    def step(self, action: int) -> tuple[dict, dict]:
        """One action from where the env is: its observation and info."""
        observation, _, _, _, info = self.env.step(action)
        self.simulated += 1
        self._here, self._now = (*(self._here or ()), action), (observation, info)
        return self._now

    def replay(self, actions: list[int]) -> tuple[dict, dict]:
        """Rebuild ``spec``, play ``actions`` and save the state (every earlier one is freed by the reset)."""
        self._saved.clear()
        observation, info = self.env.reset(options={"scene": self.spec})
        self._here, self._now, self._exact = (), (observation, info), True
        for action in actions:
            self.step(action)
        self._saved[self._here] = self.env.save_state()
        return self._now


def grasp_candidates(env: PushGraspEnv, height: np.ndarray) -> list[int]:
    """Flat grasp actions worth trying on ``height`` ``(S, S)``: every rotation at every
    :data:`GRASP_STRIDE`-th pixel over an object (walls excluded) that the lenient pads allow;
    those the hand's own pads allow first, then those :data:`MIDDLE_PAD` allows, then the rest,
    each tier in a fixed shuffled order (so that a search that stops early has seen every rotation)."""
    return [action for action, _ in _targeted_grasp_candidates(env, height)]


def _targeted_grasp_candidates(env: PushGraspEnv, height: np.ndarray) -> list[tuple[int, str]]:
    """:func:`grasp_candidates`, each with the object under its pixel in the world as it is now."""
    codec, resolution = env.codec, env.heightmap_resolution
    lenient = graspable_pairs(height, resolution, codec.num_rotations, thickness=LENIENT_PAD[0], width=LENIENT_PAD[1])
    middle = graspable_pairs(height, resolution, codec.num_rotations, thickness=MIDDLE_PAD[0], width=MIDDLE_PAD[1])
    strict = graspable_pairs(height, resolution, codec.num_rotations)
    grid = np.zeros(height.shape, dtype=bool)
    grid[::GRASP_STRIDE, ::GRASP_STRIDE] = True
    under: dict[tuple[int, int], str] = {}
    for row, col in np.argwhere(grid & (height > OCCUPIED_HEIGHT)):
        x, y = env.world.grid.pixel_to_world(row, col)
        name = env.world.object_under(float(x), float(y))
        if name is not None:
            under[(int(row), int(col))] = name
    on_object = np.zeros(height.shape, dtype=bool)
    for row, col in under:
        on_object[row, col] = True
    chosen = lenient & on_object[None]
    grasp = codec.primitives.index("grasp")
    pairs = [tuple(int(v) for v in p) for p in np.argwhere(chosen)]
    shuffle = np.random.default_rng(0).permutation(len(pairs))
    tier = [0 if strict[p] else 1 if middle[p] else 2 for p in pairs]
    ranked = sorted(range(len(pairs)), key=lambda k: (tier[k], shuffle[k]))
    return [(codec.encode(grasp, *pairs[k]), under[pairs[k][1:]]) for k in ranked]


def push_candidates(env: PushGraspEnv, height: np.ndarray) -> list[int]:
    """Flat push actions worth trying: from every :data:`PUSH_START_STRIDE`-th table pixel
    :data:`PUSH_START` from the nearest occupied pixel, towards it and at the rotations either side."""
    codec, resolution = env.codec, env.heightmap_resolution
    occupied = height > OCCUPIED_HEIGHT
    distance, nearest = distance_transform_edt(~occupied, return_indices=True)
    starts = np.zeros(height.shape, dtype=bool)
    starts[::PUSH_START_STRIDE, ::PUSH_START_STRIDE] = True
    starts &= (distance * resolution >= PUSH_START[0]) & (distance * resolution <= PUSH_START[1])
    push, step = codec.primitives.index("push"), 2 * math.pi / codec.num_rotations
    actions = []
    for row, col in np.argwhere(starts):
        towards = math.atan2(nearest[0][row, col] - row, nearest[1][row, col] - col) % (2 * math.pi)
        middle = round(towards / step)
        for rotation in (middle - 1, middle, middle + 1):
            actions.append(codec.encode(push, rotation % codec.num_rotations, int(row), int(col)))
    return actions


def _graspable_count(env: PushGraspEnv, height: np.ndarray) -> int:
    return int(graspable_pairs(height, env.heightmap_resolution, env.codec.num_rotations).sum())


class _Search:
    def __init__(self, env: PushGraspEnv, spec: SceneSpec, budget: int, pushes: bool,
                 grasps_per_state: int | None) -> None:
        self.world = _World(env, spec, budget)
        self.env, self.pushes, self.grasps_per_state = env, pushes, grasps_per_state
        self.best = OracleEpisode()

    def _record(self, actions: list[int], info: dict) -> None:
        grasped = int(info.get("objects_grasped", 0))
        if grasped > self.best.grasped or (grasped == self.best.grasped and len(actions) < len(self.best.actions)):
            self.best.actions, self.best.grasped = list(actions), grasped
            self.best.pushes = sum(self.env.codec.decode(a).primitive == "push" for a in actions)

    def run(self) -> OracleEpisode:
        _, info = self.world.at([], exact=True)
        self.best.objects = int(info["num_objects"])
        cleared = self._state([], pushes_in_a_row=0)
        self.best.exhausted = not self.world.spent
        _, info = self.world.replay(self.best.actions)  # the proof: the plan as replayed from the spec
        self.best.grasped = int(info.get("objects_grasped", 0))
        self.best.cleared = info.get("objects_remaining", 1) == 0 and int(info.get("objects_out", 0)) == 0
        self.best.diverged = cleared and not self.best.cleared
        self.best.simulated = self.world.simulated
        return self.best

    def _state(self, actions: list[int], pushes_in_a_row: int) -> bool:
        """Search on from the state ``actions`` reach (replayed); True where the table was cleared."""
        observation, info = self.world.at(actions, exact=True)
        self._record(actions, info)
        if info.get("objects_remaining", 1) == 0:
            return int(info.get("objects_out", 0)) == 0
        height = observation["height"][0].astype(np.float32)
        if self._grasps(actions, height):
            return True
        return self.pushes and pushes_in_a_row < MAX_PUSHES_IN_A_ROW and self._pushes(actions, height, pushes_in_a_row)

    def _grasps(self, actions: list[int], height: np.ndarray) -> bool:
        """Try the state's grasp candidates; search on from each that holds (replayed) an object no
        earlier branch of this state began with."""
        # the objects under the candidates are read before any try changes the world
        candidates = _targeted_grasp_candidates(self.env, height)[:self.grasps_per_state]
        first_grasped: set[str] = set()
        for action, target in candidates:
            if self.world.spent:
                return False
            if target in first_grasped:
                continue  # that object's branch was searched already
            self.world.at(actions)
            if not _held(self.world.step(action)[1], first_grasped):
                continue
            replayed = self.world.at([*actions, action], exact=True)[1]
            if _held(replayed, first_grasped):  # the restored world's try agrees with the replay
                first_grasped.add(replayed["grasped_object"])
                if self._state([*actions, action], pushes_in_a_row=0):
                    return True
        return False

    def _pushes(self, actions: list[int], height: np.ndarray, pushes_in_a_row: int) -> bool:
        scored = []
        for action in push_candidates(self.env, height):
            if self.world.spent:
                break
            self.world.at(actions)
            observation, info = self.world.step(action)
            if info["objects_out_step"] or not info["executed"] or info["changed_pixels"] == 0:
                continue
            after = observation["height"][0].astype(np.float32)
            scored.append((_graspable_count(self.env, after), info["changed_pixels"], action))
        scored.sort(key=lambda item: (-item[0], -item[1]))
        return any(self._state([*actions, action], pushes_in_a_row + 1) for _, _, action in scored[:PUSHES_TO_FOLLOW])


def _held(info: dict, first_grasped: set[str]) -> bool:
    """A grasp held an object, lost none and began no branch searched already."""
    return bool(info["grasp_success"]) and info["objects_out_step"] == 0 and info["grasped_object"] not in first_grasped


def grasp_only_search(env: PushGraspEnv, spec: SceneSpec, budget: int = 3000) -> OracleEpisode:
    """Search for an order of grasps alone that clears ``spec`` (module docstring); ``env`` must
    offer the grasp primitive. ``budget``: simulated actions at most."""
    return _Search(env, spec, budget, pushes=False, grasps_per_state=None).run()


def push_grasp_search(env: PushGraspEnv, spec: SceneSpec, budget: int = 3000,
                      grasps_per_state: int = GRASPS_PER_STATE) -> OracleEpisode:
    """Search for pushes and grasps that clear ``spec`` (module docstring); ``env`` must offer both
    primitives. ``budget``: simulated actions at most. It shows that a way exists, so it tries only
    the first ``grasps_per_state`` grasp candidates at a state before it pushes."""
    if "push" not in env.codec.primitives:
        raise ValueError(f"push_grasp_search needs an env with the push primitive; it has {env.codec.primitives}")
    return _Search(env, spec, budget, pushes=True, grasps_per_state=grasps_per_state).run()
