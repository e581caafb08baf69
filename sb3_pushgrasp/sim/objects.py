"""Objects in the simulator: catalogue shapes built from PyBullet primitives or convex meshes made
here (no asset file needed), object files (URDF, OBJ, STL), and their mass from volume and density.
The catalogue itself is :mod:`sb3_pushgrasp.sim.catalogue` (its names are offered here too)."""

from __future__ import annotations

import math

import numpy as np

from sb3_pushgrasp.sim.catalogue import (
    ALL_SHAPES,
    KNOWN_SHAPES,
    NOVEL_SHAPES,
    OBJECT_SETS,
    PALETTE,
    Part,
    ShapeSpec,
    check_object_name,
    is_object_file,
    polygon_area,
    resolve_object_set,
    shape_names,
)
from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel

__all__ = [
    "ALL_SHAPES",
    "KNOWN_SHAPES",
    "NOVEL_SHAPES",
    "OBJECT_SETS",
    "PALETTE",
    "Part",
    "ShapeSpec",
    "body_volume",
    "check_object_name",
    "create_object",
    "create_wall",
    "is_object_file",
    "polygon_area",
    "resolve_object_set",
    "shape_names",
]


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


def create_wall(client: object, position: np.ndarray, orientation: np.ndarray, extents: tuple[float, float, float],
                color: tuple[float, float, float, float], contact: ContactModel = DEFAULT_CONTACT) -> int:
    """Add a fixed box (mass 0: nothing moves it) with the objects' lateral friction.

    :param position: world position ``(3,)`` of its centre, metres.
    :param orientation: world quaternion ``(4,)`` xyzw.
    :param extents: full extents ``(x, y, z)`` in its own frame, metres.
    :return: the PyBullet body id.
    """
    c = client
    half = [e / 2.0 for e in extents]
    collision = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)  # type: ignore[attr-defined]
    visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(color))  # type: ignore[attr-defined]
    body = c.createMultiBody(0, collision, visual, basePosition=list(position),  # type: ignore[attr-defined]
                             baseOrientation=list(orientation))
    c.changeDynamics(body, -1, lateralFriction=contact.lateral_friction)  # type: ignore[attr-defined]
    return int(body)
