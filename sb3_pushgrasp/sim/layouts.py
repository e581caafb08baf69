"""Where a generator puts objects: random positions, footprints, shelf packing, palette colours."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sb3_pushgrasp.sim.catalogue import ALL_SHAPES, PALETTE
from sb3_pushgrasp.sim.scene_spec import ObjectSpec
from sb3_pushgrasp.vision.heightmap import WorkspaceBounds

__all__ = ["GENERIC_RADIUS", "extent", "footprint", "footprint_radius", "object_specs", "palette_colors", "pick_shapes",
           "random_layout", "shelf_pack"]

GENERIC_RADIUS = 0.035  # footprint radius assumed for objects loaded from files, metres


def footprint_radius(shape: str) -> float:
    return ALL_SHAPES[shape].footprint_radius if shape in ALL_SHAPES else GENERIC_RADIUS


def palette_colors(rng: np.random.Generator, count: int) -> list[tuple[float, float, float, float]]:
    order = rng.permutation(len(PALETTE))
    return [PALETTE[int(order[k % len(PALETTE)])] for k in range(count)]


def pick_shapes(rng: np.random.Generator, pool: Sequence[str], count: int) -> list[str]:
    return [pool[int(k)] for k in rng.integers(0, len(pool), size=count)]


def random_layout(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds, margin: float,
                   separate: bool) -> list[tuple[float, float]]:
    """Uniform xy positions in the bounds shrunk by ``margin``; with ``separate``, footprints avoid
    each other where 200 tries per object allow."""
    low = np.array([bounds.x[0] + margin, bounds.y[0] + margin])
    high = np.array([bounds.x[1] - margin, bounds.y[1] - margin])
    placed: list[tuple[float, float]] = []
    for shape in shapes:
        candidate = rng.uniform(low, high)
        for _ in range(200 if separate else 0):
            clear = all(math.dist(candidate, p) > footprint_radius(shape) + footprint_radius(shapes[j])
                        for j, p in enumerate(placed))
            if clear:
                break
            candidate = rng.uniform(low, high)
        placed.append((float(candidate[0]), float(candidate[1])))
    return placed


def object_specs(shapes: list[str], positions: list[tuple[float, float]], z: float | None,
             rng: np.random.Generator) -> tuple[ObjectSpec, ...]:
    """Specs at the given xy with random yaws and palette colours."""
    yaws, colors = rng.uniform(0, 2 * math.pi, len(shapes)), palette_colors(rng, len(shapes))
    return tuple(ObjectSpec(s, x, y, z, float(a), c) for s, (x, y), a, c in zip(shapes, positions, yaws, colors, strict=True))


def footprint(shape: str, yaw: float) -> tuple[float, float]:
    """Full xy extents (metres) of a shape turned by a multiple of 90 degrees."""
    half = ALL_SHAPES[shape].half_extents[:2] if shape in ALL_SHAPES else np.array([GENERIC_RADIUS] * 2)
    width, depth = 2 * float(half[0]), 2 * float(half[1])
    return (depth, width) if round(yaw / (math.pi / 2)) % 2 else (width, depth)


def shelf_pack(rng: np.random.Generator, shapes: list[str], gap: float) -> list[tuple[str, float, float, float]]:
    """Shapes side by side in rows (shelf packing) about the origin, each axis-aligned or turned by
    90 degrees: ``(shape, x, y, yaw)`` per shape, in order."""
    yaws = [float(rng.integers(0, 4)) * math.pi / 2 for _ in shapes]
    sizes = [footprint(s, a) for s, a in zip(shapes, yaws, strict=True)]
    row_limit = 1.15 * math.sqrt(sum((w + gap) * (d + gap) for w, d in sizes))
    rows: list[list[int]] = [[]]
    widths = [0.0]
    for k, (w, _) in enumerate(sizes):
        if rows[-1] and widths[-1] + w > row_limit:
            rows.append([])
            widths.append(0.0)
        rows[-1].append(k)
        widths[-1] += w + gap
    depths = [max(sizes[k][1] for k in row) + gap for row in rows]
    placed: list[tuple[str, float, float, float]] = [("", 0.0, 0.0, 0.0)] * len(shapes)
    y = -sum(depths) / 2
    for row, row_depth, row_width in zip(rows, depths, widths, strict=True):
        x = -row_width / 2
        for k in row:
            w = sizes[k][0]
            placed[k] = (shapes[k], x + w / 2, y + row_depth / 2, yaws[k])
            x += w + gap
        y += row_depth
    return placed


def extent(placed: list[tuple[str, float, float, float]]) -> tuple[float, float]:
    """Half extents (x, y) of a local layout's footprints about the origin, metres."""
    half_x = max(abs(x) + footprint(s, a)[0] / 2 for s, x, _, a in placed)
    half_y = max(abs(y) + footprint(s, a)[1] / 2 for s, _, y, a in placed)
    return half_x, half_y
