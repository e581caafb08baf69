"""Building a scene spec in a simulator: each object placed, dropped or set down, the whole settled,
and what left the workspace removed and reported."""

from __future__ import annotations

import os

import numpy as np

from sb3_pushgrasp.sim.catalogue import is_object_file
from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel
from sb3_pushgrasp.sim.objects import create_object, create_wall
from sb3_pushgrasp.sim.scene_spec import DroppedObject, ObjectSpec, SceneBuild, SceneSpec, WallSpec
from sb3_pushgrasp.sim.simulator import Simulator
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["DROP_GAP", "MAX_WALL_HEIGHT", "build_scene", "build_walls", "place_scene", "placement_problem",
           "remove_objects_outside", "wall_problem"]

DROP_GAP = 0.004  # metres between a dropped object and what it lands on
MAX_WALL_HEIGHT = 0.1  # metres: a wall is a tray side or a rail, lower than the hand's approach


def _support_height(sim: Simulator, low: np.ndarray, high: np.ndarray, ignore: int) -> float:
    """Highest surface below the xy box ``[low, high]`` (ray casts on a 4 x 4 grid), metres."""
    xs, ys = np.linspace(low[0], high[0], 4), np.linspace(low[1], high[1], 4)
    starts = [(x, y, 1.0) for x in xs for y in ys]
    ends = [(x, y, -0.1) for x in xs for y in ys]
    return sim.highest_hit(starts, ends, ignore)


def _place(sim: Simulator, spec: ObjectSpec, name: str, contact: ContactModel) -> None:
    orientation = sim.yaw_quaternion(spec.yaw)
    body = create_object(sim.client, spec.shape, np.array([spec.x, spec.y, 0.6]), orientation, spec.color, contact)
    sim.add_body(name, body, is_object=True)
    low, high = sim.aabb(name)
    bottom = (_support_height(sim, low, high, body) + DROP_GAP) if spec.z is None else spec.z + 0.0005
    # Keep the base's xy: a multi-part shape's base is its first part, off the shape frame at (x, y).
    position, _ = sim.pose(name)
    sim.set_pose(name, [position[0], position[1], position[2] - low[2] + bottom], orientation)


def _object_name(index: int, shape: str) -> str:
    stem = os.path.splitext(os.path.basename(shape))[0] if is_object_file(shape) else shape
    return f"{index:02d}_{stem}"


def remove_objects_outside(sim: Simulator, bounds: WorkspaceBounds) -> list[str]:
    """Remove the objects whose centre left the workspace (xy) or fell below the table; their names."""
    gone = []
    for name in sim.object_names:
        position, _ = sim.pose(name)
        if not bounds.contains(position[0], position[1]) or position[2] < bounds.z[0] - 0.05:
            sim.remove_body(name)
            gone.append(name)
    return gone


def placement_problem(spec: ObjectSpec, bounds: WorkspaceBounds) -> str | None:
    """Why an object cannot be placed where its spec says (outside the workspace in xy, below the
    table, above the workspace's top), or None where it can."""
    if not bounds.contains(spec.x, spec.y):
        return (f"({spec.x:.3f}, {spec.y:.3f}) is outside the workspace x in [{bounds.x[0]:.3f}, {bounds.x[1]:.3f}], "
                f"y in [{bounds.y[0]:.3f}, {bounds.y[1]:.3f}] m")
    if spec.z is not None and spec.z < bounds.z[0]:
        return f"z {spec.z:.3f} m is below the table top ({bounds.z[0]:.3f} m)"
    if spec.z is not None and spec.z > bounds.z[1]:
        return f"z {spec.z:.3f} m is above the workspace's top ({bounds.z[1]:.3f} m)"
    return None


def wall_problem(wall: WallSpec, bounds: WorkspaceBounds) -> str | None:
    """Why a wall cannot be built (its centre outside the workspace in xy, an extent not positive,
    higher than :data:`MAX_WALL_HEIGHT`), or None where it can."""
    extents = (wall.length, wall.thickness, wall.height)
    if not all(isinstance(e, (int, float)) and e > 0 for e in extents):
        return f"length, thickness and height must be positive metres, got {extents}"
    if wall.height > MAX_WALL_HEIGHT:
        return f"height {wall.height:.3f} m is above the {MAX_WALL_HEIGHT} m a wall may have"
    if not bounds.contains(wall.x, wall.y):
        return (f"centre ({wall.x:.3f}, {wall.y:.3f}) is outside the workspace x in [{bounds.x[0]:.3f}, "
                f"{bounds.x[1]:.3f}], y in [{bounds.y[0]:.3f}, {bounds.y[1]:.3f}] m")
    return None


def build_walls(sim: Simulator, walls: tuple[WallSpec, ...], bounds: WorkspaceBounds,
                contact: ContactModel = DEFAULT_CONTACT) -> None:
    """Add each wall as a fixed body ``wall_<k>`` (not an object); ``ValueError`` naming a wall
    that cannot be built (:func:`wall_problem`): a scene without its walls is another scene."""
    for index, wall in enumerate(walls):
        problem = wall_problem(wall, bounds)
        if problem is not None:
            raise ValueError(f"{wall.describe(index)}: {problem}")
        body = create_wall(sim.client, np.array([wall.x, wall.y, bounds.z[0] + wall.height / 2]),
                           sim.yaw_quaternion(wall.yaw), (wall.length, wall.thickness, wall.height), wall.color,
                           contact)
        sim.add_body(f"wall_{index}", body)


def place_scene(sim: Simulator, spec: SceneSpec, bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                steps_per_object: int = 120, settle_steps: int = 600,
                contact: ContactModel = DEFAULT_CONTACT) -> SceneBuild:
    """Build a scene's walls, add its objects one by one, settle, and discard what left the workspace.

    Objects that cannot be placed (:func:`placement_problem`) are skipped; objects that fell out
    of the workspace while the scene settled are removed. Both are reported with the reason.

    :param steps_per_object: physics budget for each object to land before the next comes.
    :param settle_steps: physics budget for the final settling.
    :param contact: density and friction of the objects.
    """
    build_walls(sim, spec.walls, bounds, contact)
    dropped, placed = [], {}
    for index, obj in enumerate(spec.objects):
        problem = placement_problem(obj, bounds)
        if problem is not None:
            dropped.append(DroppedObject(index, obj, problem))
            continue
        name = _object_name(index, obj.shape)
        _place(sim, obj, name, contact)
        placed[name] = index
        sim.settle(max_steps=steps_per_object)
    sim.settle(max_steps=settle_steps)
    for name in remove_objects_outside(sim, bounds):
        index = placed[name]
        dropped.append(DroppedObject(index, spec.objects[index], "left the workspace while the scene settled"))
    dropped.sort(key=lambda d: d.index)
    return SceneBuild(sim.object_names, dropped)


def build_scene(sim: Simulator, spec: SceneSpec, bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                steps_per_object: int = 120, settle_steps: int = 600,
                contact: ContactModel = DEFAULT_CONTACT) -> list[str]:
    """:func:`place_scene`, returning the names of the objects left in the workspace."""
    return place_scene(sim, spec, bounds, steps_per_object, settle_steps, contact).kept
