"""Where an exploring action goes: pure NumPy on the height observation (docs/design.md §8).

``"object"``: a random primitive and rotation at a random occupied pixel (a random pixel on an
empty table). ``"beside"``: grasps as ``"object"``; a push starts on the table beside an object
(``BESIDE`` metres from the nearest occupied pixel) and goes towards it. A push at an occupied
pixel starts on top of the object and mostly passes over it: in ``benchmarks/push_gains.py``
(2026-12-18, the hand with the finger speed cap) such pushes gained graspability 2 times in 32
(random scenes) and 5 in 32 (gathering), pushes beside objects 9 in 32 and 10 in 32.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.ndimage import distance_transform_edt
from stable_baselines3.common.vec_env import VecEnv

from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, OCCUPIED_HEIGHT, HeightmapGrid

__all__ = ["BESIDE", "explore_at_objects", "heightmap_resolution", "push_beside"]

BESIDE = (0.016, 0.032)  # metres from the nearest object where a "beside" push starts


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
    rotation = round((math.atan2(d_row, d_col) % (2 * math.pi)) / (2 * math.pi / num_rotations)) % num_rotations
    return int(rotation), int(row) * size + int(col)


def heightmap_resolution(env: VecEnv | None) -> float | None:
    """Metres per height-map pixel of the first env of ``env`` (its ``heightmap_resolution``, as
    :class:`~sb3_pushgrasp.envs.PushGraspEnv` has it), None where there is none."""
    if env is None or not env.has_attr("heightmap_resolution"):
        return None
    return float(env.get_attr("heightmap_resolution", [0])[0])


def explore_at_objects(height: np.ndarray, codec: ActionCodec, draw_primitive: Callable[[], int],
                       beside: bool = False, resolution: float | None = None) -> int:
    """One exploring flat action for a height map ``(S, S)`` (the ``"object"`` rule, or ``"beside"``
    with ``resolution`` metres per pixel, as :func:`push_beside`)."""
    flat = height.reshape(-1)
    if beside:
        primitive = draw_primitive()
        push = push_beside(height, codec.num_rotations, resolution) if codec.primitives[primitive] == "push" else None
        if push is not None:
            return int(codec.join(primitive, *push))
    occupied = np.nonzero(flat > OCCUPIED_HEIGHT)[0]
    pixel = np.random.choice(occupied) if len(occupied) else np.random.randint(codec.pixels)
    if not beside:
        primitive = draw_primitive()  # after the pixel: the draws of the "object" rule, in its order
    return int(codec.join(primitive, np.random.randint(codec.num_rotations), pixel))
