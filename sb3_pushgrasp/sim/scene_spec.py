"""Scenes as plain data: what a generator or a scene file returns and a simulator builds."""

from __future__ import annotations

import os
from dataclasses import dataclass

from sb3_pushgrasp.sim.catalogue import ALL_SHAPES

__all__ = ["WALL_COLOR", "DroppedObject", "ObjectSpec", "SceneBuild", "SceneSpec", "WallSpec", "object_shape"]

WALL_COLOR = (0.45, 0.36, 0.27, 1.0)  # RGBA of a wall: dark wood


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a scene.

    :param shape: catalogue name or object file path.
    :param x, y: world position of the object's frame, metres.
    :param z: height of the object's lowest point above the table, metres, or ``None`` to drop it
        onto whatever lies below.
    :param yaw: rotation about world z, radians.
    :param color: RGBA in [0, 1].
    :param line: the scene-file line it came from, or None.
    """

    shape: str
    x: float
    y: float
    z: float | None
    yaw: float
    color: tuple[float, float, float, float]
    line: int | None = None

    def describe(self, index: int) -> str:
        """``"line 12 (cube)"`` for an object from a file, else ``"object 3 (cube)"``."""
        where = f"line {self.line}" if self.line is not None else f"object {index}"
        return f"{where} ({os.path.basename(self.shape)})"


@dataclass(frozen=True)
class WallSpec:
    """A fixed box standing on the table: a tray's side, a rail. Neither grasped nor counted as an
    object; the hand, the pusher and the objects collide with it, and the cameras see it.

    :param x, y: world position of its centre, metres.
    :param yaw: direction of its length, radians counter-clockwise from +x.
    :param length, thickness, height: its extents along ``yaw``, across it and up, metres.
    :param line: the scene-file line it came from, or None.
    """

    x: float
    y: float
    yaw: float
    length: float
    thickness: float
    height: float
    color: tuple[float, float, float, float] = WALL_COLOR
    line: int | None = None

    def describe(self, index: int) -> str:
        """``"line 3 (wall)"`` for a wall from a file, else ``"wall 1"``."""
        return f"line {self.line} (wall)" if self.line is not None else f"wall {index}"


@dataclass(frozen=True)
class DroppedObject:
    """An object of a spec that is not in the built scene, and why."""

    index: int
    spec: ObjectSpec
    reason: str


@dataclass(frozen=True)
class SceneBuild:
    """What :func:`place_scene` built: the names kept, and the objects dropped with the reason."""

    kept: list[str]
    dropped: list[DroppedObject]

    def summary(self, source: str) -> str:
        """One line naming every dropped object and why, e.g. for a warning."""
        parts = [f"{d.spec.describe(d.index)}: {d.reason}" for d in self.dropped]
        total = len(self.kept) + len(self.dropped)
        return f"{source}: {len(self.dropped)} of {total} objects dropped: " + "; ".join(parts)


@dataclass(frozen=True)
class SceneSpec:
    """A scene: its objects in placement order, the scenario that made it, and the fixed walls
    built before the objects (none in most families)."""

    objects: tuple[ObjectSpec, ...]
    scenario: str
    walls: tuple[WallSpec, ...] = ()

    def count(self, novel: bool) -> int:
        """How many objects are catalogue shapes of the novel (True) or known (False) set."""
        return sum(1 for o in self.objects if o.shape in ALL_SHAPES and ALL_SHAPES[o.shape].novel == novel)


def object_shape(name: str | None) -> str | None:
    """The catalogue shape (or object file stem) in a placed object's name, ``"<index>_<shape>"``
    as placement gives them (``"03_cube"`` -> ``"cube"``)."""
    return None if name is None else name.split("_", 1)[1]
