"""Grasps of one object alone on the table, over places, yaws and rotations: what the hand can do.

A learner tries every rotation at every pixel, so the hand must take a lone object at any angle
whose width across the fingers fits the opening. :func:`sweep` grasps each catalogue shape at its
centroid pixel (as the env's grasp action would), for every rotation at which it fits, and records
the outcome and the close's contact measurements (:class:`~sb3_pushgrasp.sim.panda.GripResult`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.objects import ALL_SHAPES, ShapeSpec
from sb3_pushgrasp.sim.panda import FINGER_OPEN
from sb3_pushgrasp.sim.primitives import GRASP_DEPTH, MIN_GRASP_Z, grasp
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop
from sb3_pushgrasp.vision.heightmap import HeightmapGrid

__all__ = ["FIT_CLEARANCE", "LoneGrasp", "across_extent", "centroid", "fits_opening", "sweep"]

FIT_CLEARANCE = 0.005  # metres each open pad must keep from the object on its way down


@dataclass(frozen=True)
class LoneGrasp:
    """One grasp of a lone object: where, at which angle, what happened.

    :param penetration: deepest finger-object penetration during the close, metres (>= 0).
    :param peak_force: largest normal force on one finger pad during the close, newtons.
    """

    shape: str
    place: tuple[float, float]
    yaw: float
    rotation: int
    success: bool
    reason: str
    steps: int
    penetration: float
    peak_force: float


def _turned(points: np.ndarray, yaw: float) -> np.ndarray:
    """Shape-frame xy points ``(N, 2)`` turned ``yaw`` radians counter-clockwise: world axes."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.asarray(points) @ np.array([[c, s], [-s, c]])


def _footprint(spec: ShapeSpec, yaw: float) -> np.ndarray:
    """Corner points ``(N, 2)`` of the shape's footprint in the world's axes about its frame, metres."""
    points: list[tuple[float, float]] = []
    for part in spec.parts:
        ox, oy = part.offset[0], part.offset[1]
        if part.kind == "box":
            hx, hy = part.size[0] / 2, part.size[1] / 2
            points += [(ox + sx * hx, oy + sy * hy) for sx in (-1, 1) for sy in (-1, 1)]
        elif part.kind == "cylinder":
            r = part.size[0]
            points += [(ox + r * math.cos(a), oy + r * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 64, endpoint=False)]
        else:
            points += [(ox + x, oy + y) for x, y in part.outline]
    return _turned(np.asarray(points), yaw)


def centroid(spec: ShapeSpec, yaw: float) -> np.ndarray:
    """Volume centroid ``(2,)`` of the shape in the world's axes about its frame, metres."""
    total = np.zeros(2)
    for part in spec.parts:
        local = _polygon_centroid(np.asarray(part.outline)) if part.kind == "prism" else np.zeros(2)
        total += part.volume * (local + np.asarray(part.offset[:2]))
    return _turned(total[None] / spec.volume, yaw)[0]


def _polygon_centroid(outline: np.ndarray) -> np.ndarray:
    """Area centroid ``(2,)`` of a simple polygon ``(N, 2)`` (the shoelace formula's moments)."""
    x, y = outline[:, 0], outline[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6 * area)


def across_extent(spec: ShapeSpec, yaw: float, angle: float, point: np.ndarray) -> tuple[float, float]:
    """How far the shape reaches from ``point`` (shape-frame xy, world axes) towards either finger
    along the closing direction ``angle``: ``(reach towards -axis, reach towards +axis)``, metres."""
    projection = (_footprint(spec, yaw) - point) @ np.array([math.cos(angle), math.sin(angle)])
    return float(-projection.min()), float(projection.max())


def fits_opening(spec: ShapeSpec, yaw: float, angle: float, point: np.ndarray, clearance: float = FIT_CLEARANCE) -> bool:
    """Whether both open pads (``FINGER_OPEN`` from the centre) clear the shape by ``clearance``."""
    return max(across_extent(spec, yaw, angle, point)) <= FINGER_OPEN - clearance


def _place_lone(world: Tabletop, shape: str, x: float, y: float, yaw: float) -> str:
    world.load_scene(SceneSpec((), "empty"))
    world.add_object("target", shape, x, y, yaw)
    return "target"


def sweep(world: Tabletop, shapes: Iterable[str], places: Sequence[tuple[float, float]], yaws: Sequence[float],
          num_rotations: int = 16, grid: HeightmapGrid | None = None) -> list[LoneGrasp]:
    """Grasp each shape alone at each place and yaw, at every rotation ``2 pi r / R`` that fits.

    The grasp aims at the centre of the heightmap pixel (``grid``, default the world's) holding the
    shape's centroid, ``GRASP_DEPTH`` under its top, as the env's grasp action does.
    """
    grid = grid or world.grid
    results = []
    for shape in shapes:
        spec = ALL_SHAPES[shape]
        for x, y in places:
            for yaw in yaws:
                offset = centroid(spec, yaw)
                row, col = grid.world_to_pixel(x + offset[0], y + offset[1])
                px, py = (float(v) for v in grid.pixel_to_world(row, col))
                aim = np.array([px - x, py - y])
                for rotation in range(num_rotations):
                    angle = 2 * math.pi * rotation / num_rotations
                    if not fits_opening(spec, yaw, angle, aim):
                        continue
                    name = _place_lone(world, shape, x, y, yaw)
                    top = float(world.sim.aabb(name)[1][2])
                    result = grasp(world.robot, px, py, max(top - GRASP_DEPTH, MIN_GRASP_Z), angle, world.bounds,
                                   contact=world.contact)
                    grip = result.grip
                    results.append(LoneGrasp(shape, (x, y), yaw, rotation, result.success, result.reason, result.steps,
                                             grip.penetration if grip else 0.0, grip.peak_force if grip else 0.0))
    return results
