"""The generated scene families: random drops, gathered clusters, covering piles, packed groups and
the paper's novel/known mixes. Each generator takes a seeded ``numpy.random.Generator``, the shapes
(or counts) and the workspace, and returns a :class:`~sb3_pushgrasp.sim.scene_spec.SceneSpec`."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sb3_pushgrasp.sim.catalogue import check_object_name, shape_names
from sb3_pushgrasp.sim.layouts import object_specs, palette_colors, pick_shapes, random_layout, shelf_pack, extent
from sb3_pushgrasp.sim.scene_spec import ObjectSpec, SceneSpec
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["covering_scene", "gathering_scene", "mix_scene", "random_scene", "scattered_scene"]


def random_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """Objects dropped at uniform positions over the middle of the workspace (VPG's training scene)."""
    positions = random_layout(rng, shapes, bounds, margin=0.08, separate=False)
    return SceneSpec(object_specs(shapes, positions, None, rng), "random")


def _cluster(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds, gap: float = 0.002) -> list[ObjectSpec]:
    """Objects side by side in rows (shelf packing) at a random place in the workspace."""
    placed = shelf_pack(rng, shapes, gap)
    half_x, half_y = extent(placed)
    centre_x = rng.uniform(bounds.x[0] + half_x + 0.02, bounds.x[1] - half_x - 0.02)
    centre_y = rng.uniform(bounds.y[0] + half_y + 0.02, bounds.y[1] - half_y - 0.02)
    colors = palette_colors(rng, len(shapes))
    return [ObjectSpec(shape, centre_x + x, centre_y + y, 0.0, yaw, color)
            for (shape, x, y, yaw), color in zip(placed, colors, strict=True)]


def gathering_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """A tight cluster of touching objects (the paper's Fig. 1a)."""
    return SceneSpec(tuple(_cluster(rng, shapes, bounds)), "gathering")


def covering_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """A cluster with some objects resting on top of others (the paper's Fig. 1b).

    About 60 % of the objects form the bottom layer; each of the others is dropped on top of one.
    """
    base_count = max(1, math.ceil(0.6 * len(shapes)))
    base = _cluster(rng, shapes[:base_count], bounds)
    colors = palette_colors(rng, len(shapes))
    top = []
    for k, shape in enumerate(shapes[base_count:]):
        under = base[int(rng.integers(0, len(base)))]
        jitter = rng.uniform(-0.008, 0.008, 2)
        top.append(ObjectSpec(shape, under.x + float(jitter[0]), under.y + float(jitter[1]), None,
                              float(rng.uniform(0, 2 * math.pi)), colors[base_count + k]))
    return SceneSpec((*base, *top), "covering")


def mix_scene(rng: np.random.Generator, novel: int, known: int, bounds: WorkspaceBounds,
              novel_set: Sequence[str] | None = None, known_set: Sequence[str] | None = None) -> SceneSpec:
    """``novel`` novel and ``known`` known shapes, placed apart at random (the paper's Table I)."""
    shapes = pick_shapes(rng, list(novel_set or shape_names(novel=True)), novel)
    shapes += pick_shapes(rng, list(known_set or shape_names(novel=False)), known)
    return scattered_scene(rng, shapes, bounds, f"{novel}U+{known}K")


def scattered_scene(rng: np.random.Generator, shapes: Sequence[str], bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                    scenario: str = "scattered") -> SceneSpec:
    """Exactly these shapes, in random order, placed apart at random positions and yaws."""
    for name in shapes:
        check_object_name(name)
    ordered = [shapes[int(k)] for k in rng.permutation(len(shapes))]
    positions = random_layout(rng, ordered, bounds, margin=0.06, separate=True)
    return SceneSpec(object_specs(ordered, positions, 0.0, rng), scenario)
