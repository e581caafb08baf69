"""The two motion primitives, push and grasp, as bounded sequences of Panda moves.

Free-space travel (home to above the target and back) is a teleport of the arm, since nothing
is there to hit; every motion near the objects runs under physics with a step budget. Motions
near objects are guarded (DESIGN §4a): a descent stops where the contact force on the arm and
hand passes :attr:`ContactModel.descent_force_limit`, a push stroke where it passes
:attr:`ContactModel.push_force_limit`. A descent runs at full speed down to :data:`GUARD_MARGIN`
above the highest surface under the hand (``clear_height``, which the env reads off its height
map; without it, :data:`GUARDED_ZONE` above the target), then at the contact speed (0.1 m/s), slow
enough that the force when the hand meets something stays near the limit instead of spiking far
past it within one physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel
from sb3_pushgrasp.sim.panda import MoveResult, Panda, hand_orientation
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["GraspResult", "PushResult", "grasp", "push"]

APPROACH_CLEARANCE = 0.12  # metres above the target where the hand appears before descending
MIN_APPROACH_HEIGHT = 0.22  # metres above the table: higher than any stack in a scene
LIFT_HEIGHT = 0.25  # metres above the table after a grasp
LIFT_SLOW = 0.03  # metres of the lift at 0.2 m/s before full speed
HELD_CLEARANCE = 0.05  # a held object's lowest point must be this far above the table, metres
CLOSED_OPENING = 0.002  # fingers closer than this (metres) hold nothing
GUARDED_ZONE = 0.06  # metres above a descent's target where the contact speed starts, if no clear_height is known
GUARD_MARGIN = 0.02  # metres between the highest surface under the hand and where the contact speed starts
# Contact speed: 2.5 mm per 6 physics steps at 240 Hz = 0.1 m/s. At 0.1 m/s the contact force when a
# fingertip lands on a block peaks at 20-37 N against a 20 N limit; at 0.2 m/s, about 100 N.
CONTACT_SPACING, CONTACT_STEPS = 0.0025, 6
# After a guard stops a grasp's descent, the hand backs off this far (metres) and until the contact
# force is below RELEASE_FORCE (newtons), then closes there.
BACK_OFF, RELEASE_FORCE = 0.01, 2.0


@dataclass(frozen=True)
class GraspResult:
    """Outcome of :func:`grasp`.

    :param executed: False where the motion could not be carried out.
    :param success: an object was held after the lift (then removed from the scene).
    :param object_name: simulator name of the grasped object, or None.
    :param reason: why it failed or was not executed ("" on success).
    :param steps: physics steps used.
    :param descent_force: largest contact force on the arm and hand during the descent, newtons.
    """

    executed: bool
    success: bool
    object_name: str | None
    reason: str
    steps: int
    descent_force: float = 0.0


@dataclass(frozen=True)
class PushResult:
    """Outcome of :func:`push`.

    :param executed: False where the push could not start (unreachable, descent blocked).
    :param reason: why it was not executed or stopped short ("" otherwise).
    :param steps: physics steps used.
    :param peak_force: largest contact force on the arm and hand during descent and stroke, newtons.
    """

    executed: bool
    reason: str
    steps: int
    peak_force: float = 0.0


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


def _guarded_descent(robot: Panda, target: np.ndarray, orientation: tuple[float, ...], force_limit: float,
                     max_steps: int, tolerance: float = 0.004, clear_height: float | None = None) -> MoveResult:
    """Descend straight down to ``target``: quickly to where the contact speed starts, then at
    0.1 m/s; both parts stop where the contact force passes ``force_limit``.

    :param clear_height: world z of the highest surface under the hand (metres), or None.
    """
    zone = GUARDED_ZONE if clear_height is None else float(np.clip(clear_height + GUARD_MARGIN - target[2], 0.01, GUARDED_ZONE))
    above = target + np.array([0.0, 0.0, zone])
    fast = MoveResult(True, 0, 0.0)
    if robot.tool_pose()[0][2] > above[2]:
        fast = robot.move_tool(above, orientation, max_steps=max_steps, tolerance=0.002, force_limit=force_limit)
        if fast.stopped_by_contact:
            return fast
    slow = robot.move_tool(target, orientation, max_steps=max(0, max_steps - fast.steps), tolerance=tolerance,
                           waypoint_spacing=CONTACT_SPACING, steps_per_waypoint=CONTACT_STEPS, force_limit=force_limit)
    return MoveResult(slow.reached, fast.steps + slow.steps, slow.error, slow.stopped_by_contact,
                      max(fast.peak_force, slow.peak_force))


def _back_off(robot: Panda, orientation: tuple[float, ...], release_force: float = RELEASE_FORCE,
              clearance: float = BACK_OFF, max_distance: float = 0.02, increment: float = 0.002) -> int:
    """After a guard tripped, raise the hand ``clearance`` metres, and on in ``increment`` steps until
    the contact force is below ``release_force`` (newtons) or it rose ``max_distance``; physics steps used.

    Otherwise the fingertips rest on what stopped them, and closing fingers drag it along.
    """
    start = robot.tool_pose()[0]
    steps = 0
    for k in range(1, round(max_distance / increment) + 1):
        if k * increment > clearance and robot.contact_force() < release_force:
            break
        steps += robot.move_tool(start + np.array([0.0, 0.0, k * increment]), orientation, max_steps=CONTACT_STEPS,
                                 waypoint_spacing=increment, steps_per_waypoint=CONTACT_STEPS).steps
    return steps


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
          bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200,
          contact: ContactModel = DEFAULT_CONTACT, clear_height: float | None = None) -> GraspResult:
    """Top-down grasp: approach above, guarded descent to ``z``, close where the hand stopped, lift;
    the held object is removed.

    :param x, y, z: world target of the point between the fingertips, metres (inside ``bounds``).
    :param angle: direction along which the fingers close, radians counter-clockwise from +x.
    :param max_steps: physics step budget for the whole primitive.
    :param contact: the force limit of the descent (``descent_force_limit``).
    :param clear_height: world z (metres) of the highest surface under the open hand, where known:
        the descent slows down :data:`GUARD_MARGIN` above it (default: :data:`GUARDED_ZONE` above ``z``).
    """
    _check_target(x, y, z, angle, bounds, "angle")
    orientation = hand_orientation(robot.client, angle)
    robot.set_gripper(0.08, max_steps=0)  # open instantly while in free space
    if not _teleport_above(robot, x, y, _approach_height(z), orientation):
        robot.home()
        return GraspResult(False, False, None, "target out of the arm's reach", 0)
    steps = robot.open_gripper(max_steps=40)
    descent = _guarded_descent(robot, np.array([x, y, z]), orientation, contact.descent_force_limit, max_steps // 3,
                               clear_height=clear_height)
    steps += descent.steps
    if descent.stopped_by_contact:
        steps += _back_off(robot, orientation)
    steps += robot.close_gripper(max_steps=min(160, max(0, max_steps - steps)))
    # The first LIFT_SLOW metres at 0.2 m/s: a snatch at full speed drags the neighbours along.
    lift_start = robot.tool_pose()[0]
    steps += robot.move_tool(lift_start + np.array([0.0, 0.0, LIFT_SLOW]), orientation,
                             max_steps=max(0, max_steps - steps), waypoint_spacing=0.005).steps
    lift = robot.move_tool(np.array([x, y, bounds.z[0] + LIFT_HEIGHT]), orientation,
                           max_steps=max(0, max_steps - steps), waypoint_spacing=0.02)
    steps += lift.steps
    held = _held_object(robot, bounds.z[0])
    if held is not None:
        robot.sim.remove_body(held)
    robot.home()
    if held is None:
        reason = "nothing held after the lift" + ("" if descent.reached else " (descent blocked)")
        return GraspResult(True, False, None, reason, steps, descent.peak_force)
    return GraspResult(True, True, held, "", steps, descent.peak_force)


def push(robot: Panda, x: float, y: float, z: float, direction: float, distance: float = 0.05,
         bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200,
         contact: ContactModel = DEFAULT_CONTACT, clear_height: float | None = None) -> PushResult:
    """Push with closed fingers: guarded descent at ``(x, y, z)``, a guarded stroke of ``distance``
    along ``direction``, retract.

    :param direction: push direction, radians counter-clockwise from world +x.
    :param distance: push length, metres (the paper: 0.05).
    :param max_steps: physics step budget for the whole primitive.
    :param contact: force limits of the descent and of the stroke.
    :param clear_height: as for :func:`grasp`.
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
    descent = _guarded_descent(robot, np.array([x, y, z]), orientation, contact.descent_force_limit, max_steps // 3,
                               tolerance=0.01, clear_height=clear_height)
    steps += descent.steps
    if not descent.reached:
        robot.move_tool(np.array([x, y, _approach_height(z)]), orientation, max_steps=120, waypoint_spacing=0.03)
        robot.home()
        return PushResult(False, f"descent blocked {descent.error * 100:.1f} cm above the start", steps,
                          descent.peak_force)
    end = np.array([x + distance * math.cos(direction), y + distance * math.sin(direction), z])
    stroke = robot.move_tool(end, orientation, max_steps=max(0, max_steps - steps - 120), waypoint_spacing=0.005,
                             force_limit=contact.push_force_limit)
    steps += stroke.steps
    retract_from = robot.tool_pose()[0]
    retract = robot.move_tool(retract_from + np.array([0.0, 0.0, 0.1]), orientation, max_steps=120)
    steps += retract.steps
    robot.home()
    peak = max(descent.peak_force, stroke.peak_force)
    if stroke.stopped_by_contact:
        return PushResult(True, f"push stroke stopped by a contact force over {contact.push_force_limit:g} N", steps, peak)
    return PushResult(True, "" if stroke.reached else "push stroke stopped short", steps, peak)
