"""The shape catalogue: the known training blocks and the paper's novel shapes, as plain data
(parts, sizes, colours), and the names an ``object_set`` may give. Nothing here touches PyBullet.

Sizes suit the Panda hand: at most 7 cm across some grasp axis.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = [
    "ALL_SHAPES",
    "KNOWN_SHAPES",
    "MESH_EXTENSIONS",
    "NOVEL_SHAPES",
    "OBJECT_FILE_EXTENSIONS",
    "OBJECT_SETS",
    "PALETTE",
    "Part",
    "ShapeSpec",
    "check_object_name",
    "is_object_file",
    "polygon_area",
    "resolve_object_set",
    "shape_names",
]

# VPG-like block colours, RGBA in [0, 1].
PALETTE: tuple[tuple[float, float, float, float], ...] = (
    (0.31, 0.47, 0.71, 1.0),  # blue
    (0.35, 0.66, 0.31, 1.0),  # green
    (0.61, 0.46, 0.37, 1.0),  # brown
    (0.95, 0.56, 0.17, 1.0),  # orange
    (0.93, 0.79, 0.28, 1.0),  # yellow
    (0.73, 0.69, 0.67, 1.0),  # grey
    (0.89, 0.34, 0.35, 1.0),  # red
    (0.69, 0.48, 0.63, 1.0),  # purple
    (0.46, 0.72, 0.70, 1.0),  # cyan
    (1.00, 0.62, 0.66, 1.0),  # pink
)

MESH_EXTENSIONS = (".obj", ".stl")
OBJECT_FILE_EXTENSIONS = (".urdf", *MESH_EXTENSIONS)


@dataclass(frozen=True)
class Part:
    """One convex piece of a shape, in the shape's frame (metres).

    ``kind`` is ``"box"`` (``size`` = full extents x, y, z), ``"cylinder"`` (``size`` = radius,
    radius, height) or ``"prism"`` (``outline`` = xy polygon, counter-clockwise, extruded over
    ``size[2]``).
    """

    kind: Literal["box", "cylinder", "prism"]
    size: tuple[float, float, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    outline: tuple[tuple[float, float], ...] = ()

    @property
    def volume(self) -> float:
        """Volume of the part, cubic metres."""
        if self.kind == "box":
            return self.size[0] * self.size[1] * self.size[2]
        if self.kind == "cylinder":
            return math.pi * self.size[0] ** 2 * self.size[2]
        return polygon_area(self.outline) * self.size[2]


def polygon_area(outline: tuple[tuple[float, float], ...] | list[tuple[float, float]]) -> float:
    """Area of a simple xy polygon (shoelace formula), square metres."""
    points = np.asarray(outline, dtype=np.float64)
    x, y = points[:, 0], points[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)


@dataclass(frozen=True)
class ShapeSpec:
    """A catalogue shape: ``parts`` resting on ``z = 0`` of the shape frame.

    Its mass is not stored: it is ``volume`` × the density of the :class:`ContactModel` in use.
    """

    name: str
    parts: tuple[Part, ...]
    novel: bool = False
    description: str = field(default="", compare=False)

    @property
    def volume(self) -> float:
        """Volume of the shape, cubic metres (its parts do not overlap)."""
        return sum(part.volume for part in self.parts)

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents ``(3,)`` of the shape's bounding box, metres (about its frame origin in xy)."""
        half = np.zeros(3)
        for part in self.parts:
            reach = np.abs(part.offset) + np.asarray(part.size) / np.array([2.0, 2.0, 2.0])
            if part.kind == "cylinder":
                reach[:2] = np.abs(part.offset[:2]) + part.size[0]
            if part.kind == "prism":
                outline = np.asarray(part.outline)
                reach[:2] = np.max(np.abs(outline + np.asarray(part.offset[:2])), axis=0)
            half = np.maximum(half, reach)
        return half

    @property
    def footprint_radius(self) -> float:
        """Radius of a circle about the frame origin that covers the footprint, metres."""
        half = self.half_extents
        return float(math.hypot(half[0], half[1]))

    @property
    def height(self) -> float:
        return float(max(part.offset[2] + part.size[2] / 2.0 for part in self.parts))


def _box(x: float, y: float, z: float, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Part:
    return Part("box", (x, y, z), (offset[0], offset[1], offset[2] + z / 2.0))


def _prism(outline: list[tuple[float, float]], height: float) -> Part:
    return Part("prism", (0.0, 0.0, height), (0.0, 0.0, height / 2.0), tuple(outline))


def _regular_polygon(sides: int, radius: float) -> list[tuple[float, float]]:
    return [(radius * math.cos(2 * math.pi * k / sides), radius * math.sin(2 * math.pi * k / sides)) for k in range(sides)]


def _half_disc(radius: float, segments: int = 16) -> list[tuple[float, float]]:
    # Flat side on y = -radius/2 ... centred so the bounding box is about the origin.
    arc = [(radius * math.cos(math.pi * k / segments), radius * math.sin(math.pi * k / segments)) for k in range(segments + 1)]
    return [(x, y - radius / 2.0) for x, y in arc]


def _triangle(side: float) -> list[tuple[float, float]]:
    circumradius = side / math.sqrt(3.0)
    return [(circumradius * math.cos(a), circumradius * math.sin(a)) for a in (math.pi / 2, 7 * math.pi / 6, 11 * math.pi / 6)]


KNOWN_SHAPES: dict[str, ShapeSpec] = {
    spec.name: spec
    for spec in (
        ShapeSpec("cube", (_box(0.04, 0.04, 0.04),), description="4 cm cube"),
        ShapeSpec("cuboid", (_box(0.06, 0.04, 0.03),), description="6 x 4 x 3 cm block"),
        ShapeSpec("bar", (_box(0.09, 0.025, 0.025),), description="9 cm long bar"),
        ShapeSpec(
            "l_block",
            (_box(0.06, 0.025, 0.03, (0.0, -0.0125, 0.0)), _box(0.025, 0.035, 0.03, (0.0175, 0.0175, 0.0))),
            description="L-shaped block, 6 x 6 cm, 3 cm high",
        ),
        ShapeSpec(
            "arch",
            (
                _box(0.018, 0.03, 0.025, (-0.026, 0.0, 0.0)),
                _box(0.018, 0.03, 0.025, (0.026, 0.0, 0.0)),
                _box(0.07, 0.03, 0.015, (0.0, 0.0, 0.025)),
            ),
            description="arch: two legs and a lintel, 7 x 3 x 4 cm",
        ),
        ShapeSpec("hex_prism", (_prism(_regular_polygon(6, 0.022), 0.035),), description="hexagonal prism, 4.4 cm across"),
    )
}

NOVEL_SHAPES: dict[str, ShapeSpec] = {
    spec.name: spec
    for spec in (
        ShapeSpec("triangle", (_prism(_triangle(0.05), 0.03),), novel=True, description="triangular prism, 5 cm sides"),
        ShapeSpec("semicircle", (_prism(_half_disc(0.025), 0.03),), novel=True, description="half cylinder, 5 cm across"),
        ShapeSpec("cylinder", (Part("cylinder", (0.02, 0.02, 0.04), (0.0, 0.0, 0.02)),), novel=True,
                  description="cylinder, 4 cm across, 4 cm high"),
    )
}

ALL_SHAPES: dict[str, ShapeSpec] = {**KNOWN_SHAPES, **NOVEL_SHAPES}


def shape_names(novel: bool | None = None) -> list[str]:
    """Catalogue names: all (``None``), the known set (``False``) or the novel set (``True``)."""
    if novel is None:
        return list(ALL_SHAPES)
    return list(NOVEL_SHAPES if novel else KNOWN_SHAPES)


OBJECT_SETS = ("known", "novel", "all")  # named sets an ``object_set`` string may give


def resolve_object_set(value: str | Sequence[str] | None) -> list[str] | None:
    """An ``object_set`` as a list of names: None stays None (the known shapes); a string is one
    name: a named set (``"known"``, ``"novel"``, ``"all"``), a shape or an object file; a sequence
    is a list of shapes and files. Every name is validated (``ValueError`` naming the bad one)."""
    if value is None:
        return None
    if isinstance(value, str):
        if value in OBJECT_SETS:
            return shape_names(novel={"known": False, "novel": True, "all": None}[value])
        try:
            return [check_object_name(value)]
        except ValueError as error:
            raise ValueError(f"object_set {value!r}: {error}; or a set name: {', '.join(OBJECT_SETS)}") from None
    else:
        try:
            names = list(value)
        except TypeError:
            raise ValueError(f"object_set must be a set name ({', '.join(OBJECT_SETS)}), a shape or file name, "
                             f"or a list of them; got {value!r}") from None
    if not names:
        raise ValueError("object_set must name at least one shape or object file")
    for name in names:
        check_object_name(name)
    return names


def is_object_file(name: str) -> bool:
    """Whether ``name`` refers to an object file (URDF or mesh) rather than a catalogue shape."""
    return name.lower().endswith(OBJECT_FILE_EXTENSIONS)


def check_object_name(name: str) -> str:
    """Validate a shape name or object file path; returns it or raises ``ValueError``."""
    if not isinstance(name, str):
        raise ValueError(f"object must be a shape name or file path string, got {name!r}")
    if is_object_file(name):
        if not os.path.isfile(name) or not os.access(name, os.R_OK):
            raise ValueError(f"object file {name!r} does not exist or is not readable")
        return name
    if name not in ALL_SHAPES:
        raise ValueError(
            f"unknown shape {name!r}; allowed: {', '.join(ALL_SHAPES)}, or a path ending in {', '.join(OBJECT_FILE_EXTENSIONS)}"
        )
    return name
