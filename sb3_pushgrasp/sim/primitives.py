"""The two motion primitives, push and grasp, as bounded sequences of Panda moves.

Free-space travel (home to above the target and back) is a teleport of the arm, since nothing
is there to hit; every motion near the objects runs under physics with a step budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.panda import Panda, hand_orientation
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["GraspResult", "PushResult", "grasp", "push"]

APPROACH_CLEARANCE = 0.12  # metres above the target where the hand appears before descending
MIN_APPROACH_HEIGHT = 0.22  # metres above the table: higher than any stack in a scene
LIFT_HEIGHT = 0.25  # metres above the table after a grasp
HELD_CLEARANCE = 0.05  # a held object's lowest point must be this far above the table, metres
CLOSED_OPENING = 0.002  # fingers closer than this (metres) hold nothing


@dataclass(frozen=True)
class GraspResult:
    """Outcome of :func:`grasp`.

    :param executed: False where the motion could not be carried out.
    :param success: an object was held after the lift (then removed from the scene).
    :param object_name: simulator name of the grasped object, or None.
    :param reason: why it failed or was not executed ("" on success).
    :param steps: physics steps used.
    """

    executed: bool
    success: bool
    object_name: str | None
    reason: str
    steps: int


@dataclass(frozen=True)
class PushResult:
    """Outcome of :func:`push`: executed or not (and why), and physics steps used."""

    executed: bool
    reason: str
    steps: int


def _check_target(x: float, y: float, z: float, angle: float, bounds: WorkspaceBounds, angle_name: str) -> None:
    values = {"x": x, "y": y, "z": z, angle_name: angle}
    for name, value in values.items():
        if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
            raise ValueError(f"primitive {name} must be a finite number, got {value!r}")
    if not bounds.contains(x, y, z):
        raise ValueError(
            f"primitive target ({x:.4f}, {y:.4f}, {z:.4f}) m is outside the workspace "
            f"x in {bounds.x}, y in {bounds.y}, z in {bounds.z}"
        )


def _approach_height(z: float) -> float:
    return max(z + APPROACH_CLEARANCE, MIN_APPROACH_HEIGHT)


def _teleport_above(robot: Panda, x: float, y: float, z: float, orientation: tuple[float, ...]) -> bool:
    """Put the hand above ``(x, y)`` at ``z`` in free space; False where IK cannot reach it."""
    joints, error = robot.solve_ik(np.array([x, y, z]), orientation)
    if error > 0.005:
        return False
    robot.set_joints(joints)
    return True


def _held_object(robot: Panda, table_z: float) -> str | None:
    """Name of a scene object held between the fingers, lifted clear of the table."""
    if robot.finger_opening() < CLOSED_OPENING:
        return None
    sim = robot.sim
    touching = robot.finger_bodies_in_contact()
    for name in sim.object_names:
        if sim.body(name) in touching and sim.aabb(name)[0][2] > table_z + HELD_CLEARANCE:
            return name
    return None


def grasp(robot: Panda, x: float, y: float, z: float, angle: float,
          bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200) -> GraspResult:
    """Top-down grasp: approach above, descend to ``z``, close, lift; the held object is removed.

    :param x, y, z: world target of the point between the fingertips, metres (inside ``bounds``).
    :param angle: direction along which the fingers close, radians counter-clockwise from +x.
    :param max_steps: physics step budget for the whole primitive.
    """
    _check_target(x, y, z, angle, bounds, "angle")
    orientation = hand_orientation(robot.client, angle)
    robot.set_gripper(0.08, max_steps=0)  # open instantly while in free space
    if not _teleport_above(robot, x, y, _approach_height(z), orientation):
        robot.home()
        return GraspResult(False, False, None, "target out of the arm's reach", 0)
    steps = robot.open_gripper(max_steps=40)
    descent = robot.move_tool(np.array([x, y, z]), orientation, max_steps=max_steps // 3)
    steps += descent.steps
    steps += robot.close_gripper(max_steps=min(160, max(0, max_steps - steps)))
    lift = robot.move_tool(np.array([x, y, bounds.z[0] + LIFT_HEIGHT]), orientation,
                           max_steps=max(0, max_steps - steps), waypoint_spacing=0.02)
    steps += lift.steps
    held = _held_object(robot, bounds.z[0])
    if held is not None:
        robot.sim.remove_body(held)
    robot.home()
    if held is None:
        reason = "nothing held after the lift" + ("" if descent.reached else " (descent blocked)")
        return GraspResult(True, False, None, reason, steps)
    return GraspResult(True, True, held, "", steps)


def push(robot: Panda, x: float, y: float, z: float, direction: float, distance: float = 0.05,
         bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200) -> PushResult:
    """Push with closed fingers: descend at ``(x, y, z)``, move ``distance`` along ``direction``, retract.

    :param direction: push direction, radians counter-clockwise from world +x.
    :param distance: push length, metres (the paper: 0.05).
    :param max_steps: physics step budget for the whole primitive.
    """
    _check_target(x, y, z, direction, bounds, "direction")
    if not (isinstance(distance, (int, float)) and math.isfinite(distance) and 0 < distance <= 0.3):
        raise ValueError(f"push distance must be in (0, 0.3] m, got {distance!r}")
    # The fingers' flat side faces the push direction.
    orientation = hand_orientation(robot.client, direction + math.pi / 2)
    robot.set_gripper(0.0, max_steps=0)
    if not _teleport_above(robot, x, y, _approach_height(z), orientation):
        robot.home()
        return PushResult(False, "start out of the arm's reach", 0)
    steps = robot.close_gripper(max_steps=40)
    descent = robot.move_tool(np.array([x, y, z]), orientation, max_steps=max_steps // 3, tolerance=0.01)
    steps += descent.steps
    if not descent.reached:
        robot.move_tool(np.array([x, y, _approach_height(z)]), orientation, max_steps=120, waypoint_spacing=0.03)
        robot.home()
        return PushResult(False, f"descent blocked {descent.error * 100:.1f} cm above the start", steps)
    end = np.array([x + distance * math.cos(direction), y + distance * math.sin(direction), z])
    stroke = robot.move_tool(end, orientation, max_steps=max(0, max_steps - steps - 120), waypoint_spacing=0.005)
    steps += stroke.steps
    retract = robot.move_tool(end + np.array([0.0, 0.0, 0.1]), orientation, max_steps=120)
    steps += retract.steps
    robot.home()
    return PushResult(True, "" if stroke.reached else "push stroke stopped short", steps)
