"""The shape catalogue (known training blocks and the paper's novel shapes) and custom objects.

Every catalogue shape is built from PyBullet primitives or convex meshes made here, so no asset
file is needed. Sizes suit the Panda hand: at most 7 cm across some grasp axis.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel

__all__ = [
    "KNOWN_SHAPES",
    "NOVEL_SHAPES",
    "OBJECT_SETS",
    "PALETTE",
    "Part",
    "ShapeSpec",
    "body_volume",
    "check_object_name",
    "create_object",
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


def _prism_mesh(outline: tuple[tuple[float, float], ...], height: float) -> tuple[list[list[float]], list[int]]:
    """Vertices and triangle indices of a convex polygon extruded over ``height`` (centred in z)."""
    count = len(outline)
    vertices = [[x, y, -height / 2.0] for x, y in outline] + [[x, y, height / 2.0] for x, y in outline]
    indices: list[int] = []
    for k in range(1, count - 1):
        indices += [0, k + 1, k]  # bottom, facing down
        indices += [count, count + k, count + k + 1]  # top, facing up
    for k in range(count):
        nxt = (k + 1) % count
        indices += [k, nxt, count + nxt, k, count + nxt, count + k]
    return vertices, indices


def _part_shapes(client: object, part: Part, color: tuple[float, float, float, float]) -> tuple[int, int]:
    c = client
    if part.kind == "box":
        half = [s / 2.0 for s in part.size]
        return (c.createCollisionShape(c.GEOM_BOX, halfExtents=half),  # type: ignore[attr-defined]
                c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=color))  # type: ignore[attr-defined]
    if part.kind == "cylinder":
        radius, height = part.size[0], part.size[2]
        return (c.createCollisionShape(c.GEOM_CYLINDER, radius=radius, height=height),  # type: ignore[attr-defined]
                c.createVisualShape(c.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=color))  # type: ignore[attr-defined]
    vertices, indices = _prism_mesh(part.outline, part.size[2])
    return (c.createCollisionShape(c.GEOM_MESH, vertices=vertices),  # type: ignore[attr-defined]
            c.createVisualShape(c.GEOM_MESH, vertices=vertices, indices=indices, rgbaColor=color))  # type: ignore[attr-defined]


def _create_catalogue_object(client: object, spec: ShapeSpec, position: np.ndarray, orientation: np.ndarray,
                             color: tuple[float, float, float, float], density: float) -> int:
    c = client
    shapes = [_part_shapes(c, part, color) for part in spec.parts]
    base_collision, base_visual = shapes[0]
    offset0 = spec.parts[0].offset
    # The base is the first part; the others hang on it as fixed links.
    links = spec.parts[1:]
    body = c.createMultiBody(  # type: ignore[attr-defined]
        baseMass=density * spec.parts[0].volume,
        baseCollisionShapeIndex=base_collision,
        baseVisualShapeIndex=base_visual,
        basePosition=list(position + _rotate(orientation, c, offset0)),
        baseOrientation=list(orientation),
        linkMasses=[density * part.volume for part in links],
        linkCollisionShapeIndices=[s[0] for s in shapes[1:]],
        linkVisualShapeIndices=[s[1] for s in shapes[1:]],
        linkPositions=[list(np.subtract(p.offset, offset0)) for p in links],
        linkOrientations=[[0, 0, 0, 1]] * len(links),
        linkInertialFramePositions=[[0, 0, 0]] * len(links),
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * len(links),
        linkParentIndices=[0] * len(links),
        linkJointTypes=[c.JOINT_FIXED] * len(links),  # type: ignore[attr-defined]
        linkJointAxis=[[0, 0, 1]] * len(links),
    )
    return int(body)


def _rotate(orientation: np.ndarray, client: object, vector: tuple[float, float, float]) -> np.ndarray:
    matrix = np.asarray(client.getMatrixFromQuaternion(list(orientation))).reshape(3, 3)  # type: ignore[attr-defined]
    return matrix @ np.asarray(vector)


def _create_file_object(client: object, path: str, position: np.ndarray, orientation: np.ndarray,
                        color: tuple[float, float, float, float] | None) -> int:
    c = client
    try:
        if path.lower().endswith(".urdf"):
            body = c.loadURDF(path, basePosition=list(position), baseOrientation=list(orientation))  # type: ignore[attr-defined]
        else:
            collision = c.createCollisionShape(c.GEOM_MESH, fileName=path)  # type: ignore[attr-defined]
            visual = c.createVisualShape(c.GEOM_MESH, fileName=path, rgbaColor=color or PALETTE[0])  # type: ignore[attr-defined]
            if collision < 0 or visual < 0:
                raise RuntimeError("PyBullet could not parse the mesh")
            body = c.createMultiBody(1.0, collision, visual, list(position), list(orientation))  # type: ignore[attr-defined]
    except Exception as error:  # pybullet.error and our RuntimeError
        raise ValueError(f"object file {path!r} could not be loaded: {error}") from error
    if color is not None and path.lower().endswith(".urdf"):
        for link in range(-1, c.getNumJoints(body)):  # type: ignore[attr-defined]
            c.changeVisualShape(body, link, rgbaColor=color)  # type: ignore[attr-defined]
    return int(body)


def _shape_volume(client: object, body: int, link: int, shape: tuple) -> float:
    """Volume (m³) of one collision shape of a loaded body, from PyBullet's own description of it."""
    c = client
    geometry, dimensions = shape[2], shape[3]
    if geometry == c.GEOM_BOX:  # type: ignore[attr-defined]
        return float(np.prod(dimensions))
    if geometry == c.GEOM_SPHERE:  # type: ignore[attr-defined]
        return 4.0 / 3.0 * math.pi * dimensions[0] ** 3
    if geometry in (c.GEOM_CYLINDER, c.GEOM_CAPSULE):  # type: ignore[attr-defined]
        length, radius = dimensions[0], dimensions[1]
        cap = 4.0 / 3.0 * math.pi * radius ** 3 if geometry == c.GEOM_CAPSULE else 0.0  # type: ignore[attr-defined]
        return math.pi * radius ** 2 * length + cap
    if geometry == c.GEOM_MESH:  # type: ignore[attr-defined]
        from scipy.spatial import ConvexHull, QhullError

        _, vertices = c.getMeshData(body, link)  # type: ignore[attr-defined]  # the collision hull's vertices
        try:
            return float(ConvexHull(np.asarray(vertices)).volume) if len(vertices) >= 4 else 0.0
        except QhullError:  # flat or degenerate
            return 0.0
    return 0.0


def body_volume(client: object, body: int, link: int) -> float:
    """Volume of a link's collision geometry, cubic metres (meshes: their convex hull, as simulated)."""
    return sum(_shape_volume(client, body, link, shape)
               for shape in client.getCollisionShapeData(body, link))  # type: ignore[attr-defined]


def _set_mass_from_volume(client: object, body: int, name: str, density: float) -> None:
    """Give every link of a loaded file mass = collision volume × density, keeping its inertia's shape."""
    c = client
    total = 0.0
    for link in range(-1, c.getNumJoints(body)):  # type: ignore[attr-defined]
        volume = body_volume(c, body, link)
        old_mass, _, inertia = c.getDynamicsInfo(body, link)[:3]  # type: ignore[attr-defined]
        if volume <= 0.0 or old_mass <= 0.0:
            continue  # no collision geometry, or a fixed base: leave it
        mass = density * volume
        c.changeDynamics(body, link, mass=mass,  # type: ignore[attr-defined]
                         localInertiaDiagonal=[i * mass / old_mass for i in inertia])
        total += mass
    if total <= 0.0:
        raise ValueError(f"object file {name!r} has no collision volume to weigh (mass = volume x density)")


def create_object(
    client: object,
    name: str,
    position: np.ndarray,
    orientation: np.ndarray,
    color: tuple[float, float, float, float] | None = None,
    contact: ContactModel = DEFAULT_CONTACT,
) -> int:
    """Add a catalogue shape or an object file to a PyBullet client.

    Every link weighs its collision volume × ``contact.density`` and gets the contact model's
    lateral, rolling and spinning friction, catalogue shapes and files alike.

    :param name: catalogue shape name (see :func:`shape_names`) or a ``.urdf``/``.obj``/``.stl`` path.
    :param position: world position ``(3,)`` of the shape frame (catalogue shapes: the bottom centre).
    :param orientation: world quaternion ``(4,)`` xyzw.
    :param color: RGBA in [0, 1]; ``None`` keeps a file's own colours (catalogue: the first palette colour).
    :return: the PyBullet body id.
    """
    check_object_name(name)
    position = np.asarray(position, dtype=np.float64)
    orientation = np.asarray(orientation, dtype=np.float64)
    if is_object_file(name):
        body = _create_file_object(client, name, position, orientation, color)
        _set_mass_from_volume(client, body, name, contact.density)
    else:
        body = _create_catalogue_object(client, ALL_SHAPES[name], position, orientation, color or PALETTE[0],
                                        contact.density)
    for link in range(-1, client.getNumJoints(body)):  # type: ignore[attr-defined]
        client.changeDynamics(body, link, lateralFriction=contact.lateral_friction,  # type: ignore[attr-defined]
                              spinningFriction=contact.spinning_friction, rollingFriction=contact.rolling_friction)
    # Objects at rest sleep (contact wakes them): resting clutter then costs almost no solver time.
    client.changeDynamics(body, -1, activationState=client.ACTIVATION_STATE_ENABLE_SLEEPING)  # type: ignore[attr-defined]
    return body
