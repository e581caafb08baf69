"""Slot scenes (issue 46): bars packed side by side between two low fixed rails, where no grasp is
open until a push slides a bar along the slot.

Each bar is 9 cm long, more than the hand opens (8 cm); three or more side by side are wider than
it straddles with its pads outside the rails; the rails stop the pads beside the outer bars, and
the neighbours stop them beside the inner ones and at every corner. A push along the slot from a
bar's end slides the bars it meets out of it, and beyond the rails their ends can be gripped.
Loose objects may lie elsewhere on the table. ``scenes/slot/`` holds the shipped files that
evaluations play; the family draws new arrangements for training.
"""

from __future__ import annotations

import math
import os

import numpy as np

from sb3_pushgrasp.sim.catalogue import ALL_SHAPES, shape_names
from sb3_pushgrasp.sim.layouts import footprint_radius, palette_colors
from sb3_pushgrasp.sim.packed_scenes import PACKED_GAP
from sb3_pushgrasp.sim.scene_spec import ObjectSpec, SceneSpec, WallSpec
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["RAIL_HEIGHT", "RAIL_THICKNESS", "SLOT_BARS", "SLOT_DIR", "SLOT_YAW_JITTER", "slot_scene", "slot_suite"]

SLOT_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes", "slot")
SLOT_BARS = (3, 5)  # bars in a slot, fewest and most
RAIL_HEIGHT = 0.04  # metres: above the bars (2.5 cm), below the hand's approach
RAIL_THICKNESS = 0.01  # metres
RAIL_EXTRA = (0.0, 0.02)  # metres a rail is longer than a bar, drawn uniformly
BAR_SHIFT = 0.004  # metres a bar lies off the slot's middle along it, at most
SLOT_YAW_JITTER = math.radians(2.0)  # the slot's direction: a multiple of 22.5 degrees, give or take this
LOOSE_OBJECTS = (0, 2)  # loose known shapes elsewhere on the table, fewest and most
_CLEARANCE = 0.02  # metres between the slot's push room and a loose object or the workspace's edge


def slot_suite() -> list[str]:
    """Paths of the shipped slot arrangements (``scenes/slot/*.txt``), sorted by name."""
    names = sorted(n for n in os.listdir(SLOT_DIR) if n.endswith(".txt"))
    return [os.path.join(SLOT_DIR, name) for name in names]


def _slot(rng: np.random.Generator, bars: int, centre: np.ndarray, yaw: float,
          colors: list[tuple[float, float, float, float]]) -> tuple[list[ObjectSpec], list[WallSpec]]:
    """``bars`` bars 0.5 mm apart across the slot and the two rails pressing them, at ``centre``."""
    bar_length, bar_width = (2 * h for h in ALL_SHAPES["bar"].half_extents[:2])
    inner = bars * bar_width + (bars + 1) * PACKED_GAP
    rail_length = bar_length + float(rng.uniform(*RAIL_EXTRA))
    along, across = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
    objects = []
    for k in range(bars):
        offset = (k - (bars - 1) / 2) * (bar_width + PACKED_GAP)
        x, y = centre + offset * across + float(rng.uniform(-BAR_SHIFT, BAR_SHIFT)) * along
        objects.append(ObjectSpec("bar", float(x), float(y), 0.0, yaw % (2 * math.pi), colors[k]))
    walls = []
    for side in (-1, 1):
        x, y = centre + side * (inner / 2 + RAIL_THICKNESS / 2) * across
        walls.append(WallSpec(float(x), float(y), yaw % math.pi, rail_length, RAIL_THICKNESS, RAIL_HEIGHT))
    return objects, walls


def _room_radius(bars: int) -> float:
    """Radius of a circle about the slot's centre that holds it, the bars pushed 5 cm out, and a
    pusher's start beyond them, metres."""
    bar_half_length, bar_half_width = ALL_SHAPES["bar"].half_extents[:2]
    half_length = bar_half_length + 0.05 + 0.04
    half_width = bars * (2 * bar_half_width + PACKED_GAP) / 2 + RAIL_THICKNESS
    return math.hypot(half_length, half_width)


def _loose(rng: np.random.Generator, count: int, centre: np.ndarray, keep_out: float,
           bounds: WorkspaceBounds) -> list[tuple[str, float, float, float]]:
    """Up to ``count`` loose known shapes ``(shape, x, y, yaw)`` away from the slot and each other."""
    pool = [s for s in shape_names(novel=False) if s != "bar"]
    placed: list[tuple[str, float, float, float]] = []
    for _ in range(count):
        shape = pool[int(rng.integers(len(pool)))]
        radius = footprint_radius(shape) + _CLEARANCE
        for _ in range(100):
            x = float(rng.uniform(bounds.x[0] + radius, bounds.x[1] - radius))
            y = float(rng.uniform(bounds.y[0] + radius, bounds.y[1] - radius))
            if math.dist((x, y), centre) > keep_out + radius and all(
                    math.dist((x, y), (px, py)) > radius + footprint_radius(s) + _CLEARANCE for s, px, py, _ in placed):
                placed.append((shape, x, y, float(rng.uniform(0, 2 * math.pi))))
                break
    return placed


def slot_scene(rng: np.random.Generator, bars: int | None = None, bounds: WorkspaceBounds | None = None) -> SceneSpec:
    """A slot of ``bars`` bars (drawn from :data:`SLOT_BARS` where None) between two rails, turned to
    a multiple of 22.5 degrees (give or take :data:`SLOT_YAW_JITTER`) at a place with room to push
    the bars out either way, and 0 to 2 loose known shapes elsewhere."""
    bounds = bounds or DEFAULT_BOUNDS
    bars = int(rng.integers(SLOT_BARS[0], SLOT_BARS[1] + 1)) if bars is None else bars
    if not SLOT_BARS[0] <= bars <= SLOT_BARS[1]:
        raise ValueError(f"a slot holds {SLOT_BARS[0]} to {SLOT_BARS[1]} bars, got {bars!r}")
    yaw = int(rng.integers(16)) * math.pi / 8 + float(rng.uniform(-SLOT_YAW_JITTER, SLOT_YAW_JITTER))
    room = _room_radius(bars)
    low = np.array([bounds.x[0], bounds.y[0]]) + min(room, 0.2)
    high = np.array([bounds.x[1], bounds.y[1]]) - min(room, 0.2)
    centre = rng.uniform(low, np.maximum(high, low))
    loose = _loose(rng, int(rng.integers(LOOSE_OBJECTS[0], LOOSE_OBJECTS[1] + 1)), centre, room, bounds)
    colors = palette_colors(rng, bars + len(loose))
    objects, walls = _slot(rng, bars, centre, yaw, colors[:bars])
    objects += [ObjectSpec(s, x, y, 0.0, a, c) for (s, x, y, a), c in zip(loose, colors[bars:], strict=True)]
    return SceneSpec(tuple(objects), "slot", tuple(walls))
