"""Where an exploring action goes: pure NumPy on the height observation (docs/design.md §8).

``"object"``: a random primitive and rotation at a random occupied pixel (a random pixel on an
empty table). ``"beside"``: grasps as ``"object"``; a push starts on the table beside an object
(``BESIDE`` metres from the nearest occupied pixel) and goes towards it. A push at an occupied
pixel starts on top of the object and mostly passes over it: in ``benchmarks/push_gains.py``
(2026-12-18, the hand with the finger speed cap) such pushes gained graspability 2 times in 32
(random scenes) and 5 in 32 (gathering), pushes beside objects 9 in 32 and 10 in 32.
``"shear"``: grasps as ``"object"``; a push is Danielczuk et al. 2018's boundary shear where an
object touches another (:func:`push_shear`), else the ``"beside"`` push. On slot scenes a bar could
be grasped after 11 of 32 such pushes, after 2 of 32 ``"beside"`` pushes (``benchmarks/push_access.py``);
the project's reward paid 10 of the 11. ``"access"``: pushes as ``"shear"``; a grasp is drawn among
the (rotation, pixel) pairs where both open pads would land on free space (:func:`grasp_access`, the
pad test of :mod:`~sb3_pushgrasp.vision.graspability`), else as ``"object"``: Dex-Net's sampling of
grasps where the gripper fits, so that exploring grasps meet objects a push has just freed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt
from stable_baselines3.common.vec_env import VecEnv

from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.vision.graspability import graspable_pairs
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, OCCUPIED_HEIGHT, HeightmapGrid
from sb3_pushgrasp.vision.segments import label_segments

__all__ = ["BESIDE", "PUSH_RULES", "TOUCHING", "PadRoomGrasps", "ShearPushes", "explore_at_objects", "exploring_push",
           "grasp_access", "heightmap_resolution", "memory_candidates", "push_beside", "push_shear", "shear_candidates"]

BESIDE = (0.016, 0.032)  # metres from the nearest object where a "beside" push starts
TOUCHING = 0.01  # metres between two segments that a "shear" push separates, at most
PUSH_RULES = {"beside": "beside", "shear": "shear", "access": "shear"}  # exploration -> its push rule
COLOR_RULES = ("shear", "access")  # explorations that read the colour map


def push_beside(height: np.ndarray, num_rotations: int, resolution: float | None = None) -> tuple[int, int] | None:
    """``(rotation, flat pixel)`` of a push from a random table pixel ``BESIDE`` an object towards
    the nearest occupied pixel, for a height map ``(S, S)``; None where no such pixel exists.
    ``resolution``: metres per pixel (default: the default workspace's width / S)."""
    size = height.shape[-1]
    resolution = resolution or HeightmapGrid(DEFAULT_BOUNDS, size).resolution
    occupied = height > OCCUPIED_HEIGHT
    if not occupied.any():
        return None
    distance = distance_transform_edt(~occupied) * resolution  # metres from the nearest occupied pixel centre
    ring = np.argwhere((distance >= BESIDE[0]) & (distance <= BESIDE[1]))
    if not len(ring):
        return None
    row, col = ring[np.random.randint(len(ring))]
    objects = np.argwhere(occupied)
    d_row, d_col = objects[np.argmin(((objects - [row, col]) ** 2).sum(axis=1))] - [row, col]
    return _rotation_of(d_row, d_col, num_rotations), int(row) * size + int(col)


def _rotation_of(d_row: float, d_col: float, num_rotations: int) -> int:
    """The rotation index nearest the direction ``(d_row, d_col)`` (rows along +y, columns along +x)."""
    return round((math.atan2(d_row, d_col) % (2 * math.pi)) / (2 * math.pi / num_rotations)) % num_rotations


def _touching_neighbour(labels: np.ndarray, segment: int, resolution: float) -> int | None:
    """The segment nearest ``segment`` where it is within :data:`TOUCHING`, else None."""
    others = np.argwhere((labels > 0) & (labels != segment))
    if not len(others):
        return None
    distance = distance_transform_edt(labels != segment)[others[:, 0], others[:, 1]] * resolution
    return None if distance.min() > TOUCHING else int(labels[tuple(others[np.argmin(distance)])])


def _shear_start(labels: np.ndarray, height: np.ndarray, segment: int, neighbour: int, sign: float, offset: float,
                 resolution: float, num_rotations: int) -> tuple[int, int] | None:
    """``(rotation, flat pixel)`` pushing ``segment`` along its boundary with ``neighbour`` (``sign``
    picks the way), from ``offset`` metres beyond its trailing edge; None off the table or on an object."""
    size = height.shape[-1]
    pixels = np.argwhere(labels == segment).astype(np.float64)
    centre = pixels.mean(axis=0)
    across = np.argwhere(labels == neighbour).mean(axis=0) - centre
    along = np.array([-across[1], across[0]]) * sign / max(np.linalg.norm(across), 1e-9)
    back = ((pixels - centre) @ along).min() - offset / resolution
    row, col = np.rint(centre + back * along).astype(int)
    if not (0 <= row < size and 0 <= col < size) or height[row, col] > OCCUPIED_HEIGHT:
        return None
    return _rotation_of(along[0], along[1], num_rotations), int(row) * size + int(col)


def push_shear(height: np.ndarray, color: np.ndarray, num_rotations: int,
               resolution: float | None = None) -> tuple[int, int] | None:
    """``(rotation, flat pixel)`` of a boundary-shear push (Danielczuk et al. 2018): a random object
    segment (:func:`~sb3_pushgrasp.vision.segments.label_segments`) touching another is pushed along
    their boundary (across the line between their centroids, either way), from a table pixel
    ``BESIDE`` its trailing edge; None where no segment touches another or that pixel is off the
    table. ``height`` ``(S, S)`` metres, ``color`` ``(3, S, S)`` uint8, ``resolution`` metres a pixel."""
    resolution = resolution or HeightmapGrid(DEFAULT_BOUNDS, height.shape[-1]).resolution
    labels = label_segments(height, color, resolution)
    if labels.max() < 2:
        return None
    segment = np.random.randint(1, labels.max() + 1)
    neighbour = _touching_neighbour(labels, segment, resolution)
    if neighbour is None:
        return None
    sign = np.random.choice((-1.0, 1.0))
    return _shear_start(labels, height, segment, neighbour, sign, np.random.uniform(*BESIDE), resolution, num_rotations)


def shear_candidates(height: np.ndarray, color: np.ndarray, num_rotations: int,
                     resolution: float | None = None) -> list[tuple[int, int]]:
    """Every boundary-shear push of :func:`push_shear`, each way, from the middle of ``BESIDE``:
    ``(rotation, flat pixel)`` pairs, no random draws."""
    resolution = resolution or HeightmapGrid(DEFAULT_BOUNDS, height.shape[-1]).resolution
    labels = label_segments(height, color, resolution)
    pushes = []
    for segment in range(1, labels.max() + 1):
        neighbour = _touching_neighbour(labels, segment, resolution)
        if neighbour is None:
            continue
        for sign in (-1.0, 1.0):
            push = _shear_start(labels, height, segment, neighbour, sign, sum(BESIDE) / 2, resolution, num_rotations)
            if push is not None:
                pushes.append(push)
    return pushes


@dataclass(frozen=True)
class ShearPushes:
    """The failure memory's push candidates (``FailureMemory(push_candidates=ShearPushes(R, m))``):
    every :func:`shear_candidates` push of a scene as flat indices ``rotation * S * S + pixel`` into
    the push maps ``(R, S, S)``."""

    num_rotations: int
    resolution: float | None = None

    def __call__(self, height: np.ndarray, color: np.ndarray) -> np.ndarray:
        """``height`` ``(S, S)`` (or ``(1, S, S)``) metres, ``color`` ``(3, S, S)``: ``(N,)`` int64."""
        height = np.asarray(height).reshape(np.shape(height)[-2:])
        pairs = shear_candidates(height, np.asarray(color), self.num_rotations, self.resolution)
        return np.array([rotation * height.size + pixel for rotation, pixel in pairs], dtype=np.int64)


@dataclass(frozen=True)
class PadRoomGrasps:
    """The failure memory's grasp candidates (``FailureMemory(grasp_candidates=PadRoomGrasps(R, m))``):
    the (rotation, pixel) pairs of a scene where both open pads land on free space (``graspable_pairs``,
    ``resolution`` metres a pixel, the default workspace's where None)."""

    num_rotations: int
    resolution: float | None = None

    def __call__(self, height: np.ndarray) -> np.ndarray:
        """``height`` ``(S, S)`` (or ``(1, S, S)``) metres: ``(R, S, S)`` bool."""
        height = np.asarray(height).reshape(np.shape(height)[-2:])
        resolution = self.resolution or HeightmapGrid(DEFAULT_BOUNDS, height.shape[-1]).resolution
        return graspable_pairs(height, resolution, self.num_rotations)


def memory_candidates(pushes: str, grasps: str, num_rotations: int,
                      resolution: float | None) -> tuple[ShearPushes | None, PadRoomGrasps | None]:
    """The failure memory's ``(push_candidates, grasp_candidates)`` for ``memory_pushes`` ``pushes``
    (``"best"``: None, ``"shear"``: :class:`ShearPushes`) and ``memory_grasps`` ``grasps`` (``"any"``:
    None, ``"pads"``: :class:`PadRoomGrasps`)."""
    return (ShearPushes(num_rotations, resolution) if pushes == "shear" else None,
            PadRoomGrasps(num_rotations, resolution) if grasps == "pads" else None)


def exploring_push(height: np.ndarray, num_rotations: int, rule: str, resolution: float | None = None,
                   color: np.ndarray | None = None) -> tuple[int, int] | None:
    """``(rotation, flat pixel)`` of an exploring push by ``rule``: ``"beside"`` (:func:`push_beside`)
    or ``"shear"`` (:func:`push_shear` with ``color`` ``(3, S, S)``, else :func:`push_beside`)."""
    if rule == "shear":
        if color is None:
            raise ValueError("the 'shear' exploration needs the colour heightmap")
        push = push_shear(height, color, num_rotations, resolution)
        if push is not None:
            return push
    return push_beside(height, num_rotations, resolution)


def heightmap_resolution(env: VecEnv | None) -> float | None:
    """Metres per height-map pixel of the first env of ``env`` (its ``heightmap_resolution``, as
    :class:`~sb3_pushgrasp.envs.PushGraspEnv` has it), None where there is none."""
    if env is None or not env.has_attr("heightmap_resolution"):
        return None
    return float(env.get_attr("heightmap_resolution", [0])[0])


def grasp_access(height: np.ndarray, num_rotations: int, resolution: float | None = None) -> tuple[int, int] | None:
    """``(rotation, flat pixel)`` of a grasp drawn at random among the pairs of ``height`` ``(S, S)``
    (metres) where the open hand's pads land on free space (``graspable_pairs``, ``resolution``
    metres a pixel, the default workspace's where None); None where there is no such pair."""
    resolution = resolution or HeightmapGrid(DEFAULT_BOUNDS, height.shape[-1]).resolution
    rotations, rows, cols = np.nonzero(graspable_pairs(height, resolution, num_rotations))
    if len(rotations) == 0:
        return None
    k = np.random.randint(len(rotations))
    return int(rotations[k]), int(rows[k] * height.shape[1] + cols[k])


def explore_at_objects(height: np.ndarray, codec: ActionCodec, draw_primitive: Callable[[], int],
                       rule: str = "object", resolution: float | None = None, color: np.ndarray | None = None) -> int:
    """One exploring flat action for a height map ``(S, S)`` by ``rule``: ``"object"``, ``"beside"``
    (:func:`push_beside`, ``resolution`` metres a pixel), ``"shear"`` (:func:`push_shear` with the
    ``color`` ``(3, S, S)``, else :func:`push_beside`) or ``"access"`` (pushes as ``"shear"``, grasps
    by :func:`grasp_access`, else as ``"object"``)."""
    flat = height.reshape(-1)
    if rule in PUSH_RULES:
        primitive = draw_primitive()
        is_push = codec.primitives[primitive] == "push"
        chosen = (exploring_push(height, codec.num_rotations, PUSH_RULES[rule], resolution, color) if is_push
                  else grasp_access(height, codec.num_rotations, resolution) if rule == "access" else None)
        if chosen is not None:
            return int(codec.join(primitive, *chosen))
    occupied = np.nonzero(flat > OCCUPIED_HEIGHT)[0]
    pixel = np.random.choice(occupied) if len(occupied) else np.random.randint(codec.pixels)
    if rule == "object":
        primitive = draw_primitive()  # after the pixel: the draws of the "object" rule, in its order
    return int(codec.join(primitive, np.random.randint(codec.num_rotations), pixel))
