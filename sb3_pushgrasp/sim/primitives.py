"""The two motion primitives, push and grasp, as bounded sequences of Panda moves.

Motion through free space is kinematic (no physics step), since nothing is there to hit: the arm
appears above the target, descends by IK until any part of it is
:data:`~sb3_pushgrasp.sim.panda.MOTION_MARGIN` from the next body on its way, and the fingers close
freely up to the first body they would meet. Every motion that can touch runs under physics with a
step budget and is guarded (docs/design.md §4a): the rest of a descent at the contact speed (0.05 m/s),
stopping where the contact force on the arm and hand passes
:attr:`ContactModel.descent_force_limit`; a push stroke (kinematic, too, up to the margin from
what it meets), stopping where it passes :attr:`ContactModel.push_force_limit`; the close at the
Franka Hand's speed and force; the lift until the held object is clear of everything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel
from sb3_pushgrasp.sim.motion import GripResult, MoveResult
from sb3_pushgrasp.sim.panda import Panda
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = ["GRASP_DEPTH", "MIN_GRASP_Z", "GraspResult", "PushResult", "grasp", "push"]

GRASP_DEPTH = 0.03  # the env grasps this far below the local surface, metres
MIN_GRASP_Z = 0.01  # never lower than this above the table (fingertips just clear it), metres
APPROACH_CLEARANCE = 0.12  # metres above the target where the hand appears before descending
MIN_APPROACH_HEIGHT = 0.22  # metres above the table: higher than any stack in a scene
LIFT_SLOW = 0.03  # metres of the lift at 0.2 m/s before full speed
HELD_CLEARANCE = 0.05  # a held object's lowest point must be this far above the table, metres
CLEAR_OF_OTHERS = 0.02  # ... and this far above every other object's top, metres
HOLD_STEPS = 24  # physics steps the lifted object must stay between the pads (0.1 s)
LIFT_HEIGHT = 0.25  # metres above the table: the lift never goes higher
CLOSED_OPENING = 0.002  # fingers closer than this (metres) hold nothing
# Contact speed: 1.25 mm per 6 physics steps at 240 Hz = 0.05 m/s. The box pads are rigid, so a pad
# landing flat on a block stops the arm within one 4 ms step: at 0.05 m/s the force peaks near 32 N
# against the 20 N limit, at 0.1 m/s near 64 N. Only the last MOTION_MARGIN before a contact runs at it.
CONTACT_SPACING, CONTACT_STEPS = 0.00125, 6
# After a guard stops a grasp's descent, the hand backs off this far (metres) and until the contact
# force is below RELEASE_FORCE (newtons), then closes there.
BACK_OFF, RELEASE_FORCE = 0.01, 2.0
RETRACT = 0.02  # metres a push rises under physics before the arm goes home


@dataclass(frozen=True)
class GraspResult:
    """Outcome of :func:`grasp`.

    :param executed: False where the motion could not be carried out.
    :param success: an object was held after the lift (then removed from the scene).
    :param object_name: simulator name of the grasped object, or None.
    :param reason: why it failed or was not executed ("" on success).
    :param steps: physics steps used.
    :param descent_force: largest contact force on the arm and hand during the descent, newtons.
    :param grip: the close of the fingers (None where the grasp was not executed).
    """

    executed: bool
    success: bool
    object_name: str | None
    reason: str
    steps: int
    descent_force: float = 0.0
    grip: GripResult | None = None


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


def _free_then_guarded(robot: Panda, goal: np.ndarray, orientation: tuple[float, ...], **move: object) -> MoveResult:
    """Move the tool to ``goal`` kinematically while nothing is within reach, then the rest under
    physics (:meth:`Panda.move_tool` with ``move``); a goal reached freely took no physics step."""
    if robot.move_tool_freely(goal, orientation):
        return MoveResult(True, 0, float(np.linalg.norm(robot.tool_pose()[0] - goal)))
    return robot.move_tool(goal, orientation, **move)  # type: ignore[arg-type]


def _guarded_descent(robot: Panda, target: np.ndarray, orientation: tuple[float, ...], force_limit: float,
                     max_steps: int, tolerance: float = 0.004) -> MoveResult:
    """Descend straight down to ``target``: kinematically while nothing is within reach, then at
    the contact speed (0.05 m/s) under physics, stopping where the contact force passes ``force_limit``."""
    return _free_then_guarded(robot, target, orientation, max_steps=max_steps, tolerance=tolerance,
                              waypoint_spacing=CONTACT_SPACING, steps_per_waypoint=CONTACT_STEPS,
                              force_limit=force_limit)


def _guarded_stroke(robot: Panda, end: np.ndarray, orientation: tuple[float, ...], force_limit: float,
                    max_steps: int) -> MoveResult:
    """The push stroke to ``end``: kinematically while nothing is within reach, then at 0.2 m/s
    under physics (5 mm per 6 steps), stopping where the contact force passes ``force_limit``."""
    return _free_then_guarded(robot, end, orientation, max_steps=max_steps, waypoint_spacing=0.005,
                              force_limit=force_limit)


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
    """Name of a scene object held between both finger pads, lifted clear of the table."""
    if robot.finger_opening() < CLOSED_OPENING:
        return None
    sim = robot.sim
    between = robot.bodies_between_pads()
    for name in sim.object_names:
        if sim.body(name) in between and sim.aabb(name)[0][2] > table_z + HELD_CLEARANCE:
            return name
    return None


def _clear_of_others(robot: Panda, table_z: float) -> bool:
    """Whether an object between the pads hangs :data:`HELD_CLEARANCE` above the table and
    :data:`CLEAR_OF_OTHERS` above every other object: nothing else can touch it any more."""
    sim = robot.sim
    between = robot.bodies_between_pads()
    held = [name for name in sim.object_names if sim.body(name) in between]
    if len(held) != 1:
        return False
    bottom = sim.aabb(held[0])[0][2]
    others = [sim.aabb(name)[1][2] for name in sim.object_names if name != held[0]]
    return bottom > max([table_z + HELD_CLEARANCE, *(top + CLEAR_OF_OTHERS for top in others)])


def _lift(robot: Panda, x: float, y: float, orientation: tuple[float, ...], table_z: float, max_steps: int) -> int:
    """Raise the hand (not at all where nothing is between the pads and nothing presses on the hand
    with :data:`RELEASE_FORCE`: the arm then goes home through free space): :data:`LIFT_SLOW` at
    0.2 m/s (a snatch drags the neighbours along), then, where a body is between the pads, at full
    speed until it is clear of everything (:func:`_clear_of_others`), at most to
    :data:`LIFT_HEIGHT`, and hold it :data:`HOLD_STEPS` steps. Physics steps used."""
    if not robot.bodies_between_pads() and robot.contact_force() < RELEASE_FORCE:
        return 0  # nothing to carry and nothing pressed: the way up is free space, and the arm goes home
    start = robot.tool_pose()[0]
    steps = robot.move_tool(start + np.array([0.0, 0.0, LIFT_SLOW]), orientation, max_steps=max_steps,
                            waypoint_spacing=0.005).steps
    if not robot.bodies_between_pads():
        return steps  # nothing to carry: the rest of the way up is free space
    top = table_z + LIFT_HEIGHT
    while steps < max_steps and not _clear_of_others(robot, table_z):
        here = robot.tool_pose()[0]
        if here[2] >= top - 1e-3:
            break
        goal = np.array([x, y, min(here[2] + 0.02, top)])
        steps += robot.move_tool(goal, orientation, max_steps=min(6, max_steps - steps), waypoint_spacing=0.02).steps
    hold = min(HOLD_STEPS, max(0, max_steps - steps))
    robot.sim.step(hold)
    return steps + hold


def grasp(robot: Panda, x: float, y: float, z: float, angle: float,
          bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200,
          contact: ContactModel = DEFAULT_CONTACT) -> GraspResult:
    """Top-down grasp: approach above, guarded descent to ``z``, close where the hand stopped, lift;
    the held object is removed.

    :param x, y, z: world target of the point between the fingertips, metres (inside ``bounds``).
    :param angle: direction along which the fingers close, radians counter-clockwise from +x.
    :param max_steps: physics step budget for the whole primitive.
    :param contact: the force limit of the descent (``descent_force_limit``).
    """
    _check_target(x, y, z, angle, bounds, "angle")
    orientation = robot.down_orientation(angle)
    robot.set_fingers(0.08)  # open while in free space
    if not _teleport_above(robot, x, y, _approach_height(z), orientation):
        robot.home()
        return GraspResult(False, False, None, "target out of the arm's reach", 0)
    descent = _guarded_descent(robot, np.array([x, y, z]), orientation, contact.descent_force_limit, max_steps // 3)
    steps = descent.steps
    if descent.stopped_by_contact:
        steps += _back_off(robot, orientation)
    grip = robot.close_gripper(max_steps=min(400, max(0, max_steps - steps)))
    steps += grip.steps
    steps += _lift(robot, x, y, orientation, bounds.z[0], max(0, max_steps - steps))
    held = _held_object(robot, bounds.z[0])
    if held is not None:
        robot.sim.remove_body(held)
    robot.home()
    if held is None:
        reason = "nothing held after the lift" + ("" if descent.reached else " (descent blocked)")
        return GraspResult(True, False, None, reason, steps, descent.peak_force, grip)
    return GraspResult(True, True, held, "", steps, descent.peak_force, grip)


def push(robot: Panda, x: float, y: float, z: float, direction: float, distance: float = 0.05,
         bounds: WorkspaceBounds = DEFAULT_BOUNDS, max_steps: int = 1200,
         contact: ContactModel = DEFAULT_CONTACT) -> PushResult:
    """Push with closed fingers: guarded descent at ``(x, y, z)``, a guarded stroke of ``distance``
    along ``direction``, a short retract, home.

    :param direction: push direction, radians counter-clockwise from world +x.
    :param distance: push length, metres (the paper: 0.05).
    :param max_steps: physics step budget for the whole primitive.
    :param contact: force limits of the descent and of the stroke.
    """
    _check_target(x, y, z, direction, bounds, "direction")
    if not (isinstance(distance, (int, float)) and math.isfinite(distance) and 0 < distance <= 0.3):
        raise ValueError(f"push distance must be in (0, 0.3] m, got {distance!r}")
    # The fingers' flat side faces the push direction.
    orientation = robot.down_orientation(direction + math.pi / 2)
    robot.set_fingers(0.0)  # closed while in free space
    if not _teleport_above(robot, x, y, _approach_height(z), orientation):
        robot.home()
        return PushResult(False, "start out of the arm's reach", 0)
    descent = _guarded_descent(robot, np.array([x, y, z]), orientation, contact.descent_force_limit, max_steps // 3,
                               tolerance=0.01)
    steps = descent.steps
    if not descent.reached:
        if descent.stopped_by_contact:
            steps += _back_off(robot, orientation)  # off what stopped it, under physics
        robot.home()
        return PushResult(False, f"descent blocked {descent.error * 100:.1f} cm above the start", steps,
                          descent.peak_force)
    end = np.array([x + distance * math.cos(direction), y + distance * math.sin(direction), z])
    stroke = _guarded_stroke(robot, end, orientation, contact.push_force_limit, max(0, max_steps - steps - 24))
    steps += stroke.steps
    if stroke.steps > 0:  # it met something: up and off it under physics; the rest of the way is free space
        retract_from = robot.tool_pose()[0]
        steps += robot.move_tool(retract_from + np.array([0.0, 0.0, RETRACT]), orientation, max_steps=24,
                                 waypoint_spacing=0.01).steps
    robot.home()
    peak = max(descent.peak_force, stroke.peak_force)
    if stroke.stopped_by_contact:
        return PushResult(True, f"push stroke stopped by a contact force over {contact.push_force_limit:g} N", steps, peak)
    return PushResult(True, "" if stroke.reached else "push stroke stopped short", steps, peak)
