"""Packed scenes: the challenging arrangements of issue 10, objects 0.5 mm apart in groups."""

from __future__ import annotations

import math

import numpy as np

from sb3_pushgrasp.sim.layouts import footprint, footprint_radius, palette_colors, shelf_pack
from sb3_pushgrasp.sim.scene_spec import ObjectSpec, SceneSpec
from sb3_pushgrasp.vision.heightmap import WorkspaceBounds

__all__ = ["PACKED_GAP", "PACKED_GROUPS", "packed_scene"]

PACKED_GAP = 0.0005  # metres between neighbours in a packed scene (the issue: gaps of at most 1 mm)
PACKED_GROUPS = ("row", "block", "enclosed", "leaning")

_Local = list[tuple[str, float, float, float, float | None]]  # shape, x, y, yaw, z (None: dropped)


def _row_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """Shapes in one line along local x, touching (gaps of PACKED_GAP)."""
    yaws = [float(rng.integers(0, 2)) * math.pi / 2 for _ in shapes]
    widths = [footprint(s, a)[0] for s, a in zip(shapes, yaws, strict=True)]
    x = -(sum(widths) + PACKED_GAP * (len(shapes) - 1)) / 2
    local: _Local = []
    for shape, yaw, width in zip(shapes, yaws, widths, strict=True):
        local.append((shape, x + width / 2, 0.0, yaw, 0.0))
        x += width + PACKED_GAP
    return local


def _block_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """Shapes shelf-packed into a compact block (rows touching rows)."""
    return [(shape, x, y, yaw, 0.0) for shape, x, y, yaw in shelf_pack(rng, shapes, PACKED_GAP)]


def _enclosed_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """The first shape in the middle, up to four others touching it on its four sides."""
    centre = shapes[0]
    yaw = float(rng.integers(0, 2)) * math.pi / 2
    width, depth = footprint(centre, yaw)
    local: _Local = [(centre, 0.0, 0.0, yaw, 0.0)]
    for shape, (dx, dy) in zip(shapes[1:5], ((1, 0), (-1, 0), (0, 1), (0, -1)), strict=False):
        # Turn each neighbour so its long side lies against the middle one.
        side_yaw = 0.0 if dy else math.pi / 2
        w, d = footprint(shape, side_yaw)
        x = dx * (width / 2 + PACKED_GAP + w / 2)
        y = dy * (depth / 2 + PACKED_GAP + d / 2)
        local.append((shape, x, y, side_yaw, 0.0))
    return local


def _leaning_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """The second shape dropped half over the edge of the first, so that it comes to lean on it."""
    base, leaner = shapes[0], shapes[1]
    base_width = footprint(base, 0.0)[0]
    leaner_length = footprint(leaner, 0.0)[0]
    offset = base_width / 2 + 0.3 * leaner_length
    return [(base, 0.0, 0.0, 0.0, 0.0), (leaner, offset, 0.0, 0.0, None)]


_GROUP_BUILDERS = {"row": _row_group, "block": _block_group, "enclosed": _enclosed_group, "leaning": _leaning_group}
_GROUP_SIZES = {"row": (2, 5), "block": (4, 9), "enclosed": (3, 5), "leaning": (2, 2)}


def _group_kinds(rng: np.random.Generator, count: int) -> list[tuple[str, int]]:
    """Split ``count`` objects into packed groups, ``(kind, size)`` each. Objects too few for the
    kind drawn last join the group before as a block (a scene of one object is a row of one)."""
    groups: list[tuple[str, int]] = []
    left = count
    while left > 0:
        kind = PACKED_GROUPS[int(rng.integers(len(PACKED_GROUPS)))]
        low, high = _GROUP_SIZES[kind]
        if left < low:
            if groups:
                groups[-1] = ("block", groups[-1][1] + left)
            else:
                groups.append(("row", left))
            break
        size = int(rng.integers(low, min(high, left) + 1))
        groups.append((kind, size))
        left -= size
    return groups


def _place_groups(rng: np.random.Generator, groups: list[_Local], bounds: WorkspaceBounds) -> list[_Local]:
    """Turn each group by a random yaw and put it at a random place apart from the others."""
    placed: list[tuple[float, float, float]] = []  # centre x, y and radius of each group
    result: list[_Local] = []
    for local in groups:
        radius = max(math.hypot(x, y) + footprint_radius(shape) for shape, x, y, _, _ in local)
        turn = float(rng.uniform(0, 2 * math.pi))
        low = np.array([bounds.x[0], bounds.y[0]]) + radius + 0.01
        high = np.array([bounds.x[1], bounds.y[1]]) - radius - 0.01
        centre = rng.uniform(low, np.maximum(high, low))
        for _ in range(200):
            if all(math.dist(centre, (cx, cy)) > radius + r + 0.01 for cx, cy, r in placed):
                break
            centre = rng.uniform(low, np.maximum(high, low))
        placed.append((float(centre[0]), float(centre[1]), radius))
        cos, sin = math.cos(turn), math.sin(turn)
        result.append([(shape, float(centre[0] + cos * x - sin * y), float(centre[1] + sin * x + cos * y),
                        (yaw + turn) % (2 * math.pi), z) for shape, x, y, yaw, z in local])
    return result


def packed_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """Objects in contact (gaps of 0.5 mm): rows, compact blocks, an object enclosed by others on
    its four sides, and leaning pairs; each group turned by a random yaw and placed apart from the
    others. A grasp into one of these must first make room, by a push."""
    groups: list[_Local] = []
    start = 0
    for kind, size in _group_kinds(rng, len(shapes)):
        groups.append(_GROUP_BUILDERS[kind](rng, shapes[start:start + size]))
        start += size
    colors = iter(palette_colors(rng, len(shapes)))
    return SceneSpec(tuple(ObjectSpec(shape, x, y, z, yaw, next(colors))
                           for group in _place_groups(rng, groups, bounds) for shape, x, y, yaw, z in group), "packed")
