"""Franka Panda arm and hand from ``pybullet_data``: IK moves and gripper, each with a step budget."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT
from sb3_pushgrasp.sim.fingers import GRIP_SUBSTEPS, FingerPress
from sb3_pushgrasp.sim.hand import FINGER_SPEED, GRIP_FORCE_PEAK, panda_urdf
from sb3_pushgrasp.sim.motion import GripResult, Guard, MoveResult
from sb3_pushgrasp.sim.simulator import Simulator

__all__ = ["GripResult", "MoveResult", "Panda"]

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TOOL_LINK = 11  # panda_grasptarget: between the fingertips, 10.5 cm below the hand flange
LOWER_LIMITS = (-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671)
UPPER_LIMITS = (2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671)
ARM_FORCES = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
# PyBullet's position motor asks for a joint speed of gain x error / time step: the gain is divided
# by the sub-steps (see Simulator.set_substeps), so the arm moves alike however finely steps are solved.
ARM_POSITION_GAIN = 0.3
# Folded back over the base: the arm stays out of both cameras' view of the workspace.
HOME_JOINTS = (0.0, -1.3, 0.0, -2.9, 0.0, 1.65, math.pi / 4)
# Rest pose for IK null space: elbow up, hand pointing down.
IK_REST = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, math.pi / 4)
FINGER_OPEN = 0.04  # metres per finger
HAND_LINK = 8
# Free-space motions stop this far (metres) from anything they would touch; physics takes over there.
FINGER_MARGIN = 0.002
MOTION_MARGIN = 0.005
GRIP_SETTLE_STEPS = 8  # a close ends when both fingers have been still this many physics steps
SHUT_OPENING = 5e-4  # metres between the pads: the fingers are shut
# While pads meet a body, the solver needs more iterations: with 20 a finger sinks into a light block
# (the motor, the block and the other finger in one chain converge slowly). Over the lone-grasp sweep
# (952 closes) the deepest penetration was 6.2 mm with 40, 0.84 mm with 60 and with 80, 0.64 mm with 150.
GRIP_SOLVER_ITERATIONS = 80


def hand_orientation(client: object, finger_angle: float) -> tuple[float, ...]:
    """Quaternion of a hand pointing straight down whose fingers close along ``finger_angle``.

    ``finger_angle`` is counter-clockwise from world +x seen from above (radians); the hand's
    finger axis (its y axis) ends up along ``(cos a, sin a)``. Angles a and a + pi give the same
    grasp; the yaw is folded into the wrist's comfortable range.
    """
    yaw = (finger_angle + math.pi / 2 + math.pi / 2) % math.pi - math.pi / 2  # fold into [-pi/2, pi/2)
    return tuple(client.getQuaternionFromEuler([math.pi, 0.0, yaw]))  # type: ignore[attr-defined]


class Panda:
    """A fixed-base Franka Panda with the standard hand.

    :param sim: the simulator it lives in (registered there as ``name``).
    :param base_position: world position of the base, metres.
    :param finger_force: gripper closing force per finger, newtons (default: the Franka Hand's
        continuous grasping force, :attr:`ContactModel.grip_force`).
    :param visuals: load the arm's visual meshes (False: no camera sees it; 5x faster to build).
    """

    def __init__(self, sim: Simulator, base_position: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 finger_force: float = DEFAULT_CONTACT.grip_force, name: str = "panda", visuals: bool = True) -> None:
        if not 0 < finger_force <= GRIP_FORCE_PEAK / 2:
            raise ValueError(f"finger_force must be in (0, {GRIP_FORCE_PEAK / 2:g}] N (the Franka Hand's peak "
                             f"{GRIP_FORCE_PEAK:g} N is motor plus coupling), got {finger_force!r}")
        self.sim = sim
        self.client = sim.client
        self.name = name
        self.finger_force = finger_force
        # No self-collision: the arm only moves vertically over the table, and the checks cost physics time.
        self.body = self.client.loadURDF(panda_urdf(visuals), basePosition=base_position, useFixedBase=True)
        sim.add_body(name, self.body)
        for finger in FINGER_JOINTS:
            self.client.changeDynamics(self.body, finger, lateralFriction=1.5, spinningFriction=0.01)
        self._couple_fingers()
        self._press = FingerPress(self.client, self.body, FINGER_JOINTS, finger_force)
        sim.before_every_step(self._press_fingers)
        self._finger_target = FINGER_OPEN
        self._colors = {shape[1]: shape[7] for shape in self.client.getVisualShapeData(self.body)}
        self.home()

    def _couple_fingers(self) -> None:
        """The hand's rack and pinion: a gear constraint keeps both fingers at the same opening, so
        the hand centres what it closes on. Its force is capped at one finger's motor force, so no
        pad ever presses harder than :data:`GRIP_FORCE_PEAK`."""
        gear = self.client.createConstraint(self.body, FINGER_JOINTS[0], self.body, FINGER_JOINTS[1],
                                            self.client.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0])
        self.client.changeConstraint(gear, gearRatio=-1, erp=0.2, maxForce=self.finger_force)

    @contextmanager
    def hidden(self) -> Iterator[None]:
        """Make the arm invisible to cameras inside the block (it keeps colliding)."""
        for link in self._colors:
            self.client.changeVisualShape(self.body, link, rgbaColor=(0, 0, 0, 0))
        try:
            yield
        finally:
            for link, color in self._colors.items():
                self.client.changeVisualShape(self.body, link, rgbaColor=color)

    # -- state ----------------------------------------------------------------------------------
    def joint_positions(self) -> np.ndarray:
        """The 7 arm joint angles, radians."""
        return np.array([s[0] for s in self.client.getJointStates(self.body, ARM_JOINTS)])

    def down_orientation(self, finger_angle: float) -> tuple[float, ...]:
        """The hand pointing straight down, fingers closing along ``finger_angle`` (:func:`hand_orientation`)."""
        return hand_orientation(self.client, finger_angle)

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position ``(3,)`` and quaternion ``(4,)`` of the point between the fingertips."""
        state = self.client.getLinkState(self.body, TOOL_LINK, computeForwardKinematics=True)
        return np.array(state[4]), np.array(state[5])

    def finger_opening(self) -> float:
        """Distance between the fingers, metres (0 = fully closed, 0.08 = open)."""
        return float(sum(s[0] for s in self.client.getJointStates(self.body, FINGER_JOINTS)))

    def contact_force(self) -> float:
        """Total normal force on the arm and hand from every other body (objects, table), newtons."""
        return float(sum(contact[9] for contact in self.client.getContactPoints(bodyA=self.body)
                         if contact[2] != self.body))

    def bodies_between_pads(self) -> set[int]:
        """Ids of bodies touching both fingers: what the hand holds."""
        left, right = (self._finger_touch(finger)[0] for finger in FINGER_JOINTS)
        return left & right

    def _finger_touch(self, finger: int) -> tuple[set[int], float, float]:
        """Bodies touching one finger, the total normal force on it (N) and its deepest penetration (m)."""
        bodies, force, depth = set(), 0.0, 0.0
        for contact in self.client.getContactPoints(bodyA=self.body, linkIndexA=finger):
            if contact[2] == self.body:
                continue
            bodies.add(contact[2])
            force += contact[9]
            depth = max(depth, -contact[8])
        return bodies, force, depth

    def _other_bodies(self, include_table: bool = True) -> list[int]:
        return [self.sim.body(name) for name in self.sim.body_names
                if name != self.name and (include_table or name != self.sim.TABLE_NAME)]

    def _clearance(self, links: tuple[int, ...] | None, direction: np.ndarray, search: float,
                   include_table: bool = True) -> float:
        """How far (metres, at most ``search``) the robot's ``links`` (None: all) can move along the
        world unit vector ``direction`` before meeting another body.

        Only closest points that the motion approaches count, each at its distance over the
        approach rate (a point beside a finger moving past it does not stop it); a free-space motion
        advances part of this at a time and asks again, so curved and corner contacts are followed.
        """
        best = search
        for other in self._other_bodies(include_table):
            for link in links if links is not None else (None,):
                kwargs = {} if link is None else {"linkIndexA": link}
                for point in self.client.getClosestPoints(self.body, other, search, **kwargs):
                    if point[3] == -1:
                        continue  # the fixed base stands on the table and never moves
                    approach = -float(np.dot(direction, point[7]))  # normal on B points from B to A
                    if approach > 0.2:
                        best = min(best, max(point[8], 0.0) / approach)
        return best

    def _hand_axis(self) -> np.ndarray:
        """World direction ``(3,)`` in which the left finger opens (the hand's y axis)."""
        quaternion = self.client.getLinkState(self.body, HAND_LINK, computeForwardKinematics=True)[5]
        return np.asarray(self.client.getMatrixFromQuaternion(quaternion)).reshape(3, 3)[:, 1]

    # -- teleporting (free space only) -----------------------------------------------------------
    def set_joints(self, joints: tuple[float, ...] | np.ndarray) -> None:
        """Put the arm at ``joints`` instantly and hold it there (use only where nothing is hit)."""
        for joint, angle in zip(ARM_JOINTS, joints, strict=True):
            self.client.resetJointState(self.body, joint, float(angle))
        for finger in FINGER_JOINTS:
            self.client.resetJointState(self.body, finger, self._finger_target)
        self._hold(np.asarray(joints))

    def home(self) -> None:
        """Teleport to the home pose, out of the cameras' view of the workspace."""
        self.set_joints(HOME_JOINTS)

    def solve_ik(self, position: np.ndarray, orientation: tuple[float, ...], iterations: int = 30,
                 tolerance: float = 2e-4) -> tuple[np.ndarray, float]:
        """Joint angles that put the tool at ``position`` with ``orientation`` (accurate IK).

        The arm is moved through the iterations and restored afterwards.
        :return: ``(joints (7,), position error in metres)``.
        """
        saved = [s[:2] for s in self.client.getJointStates(self.body, ARM_JOINTS)]
        ranges = [u - lo for u, lo in zip(UPPER_LIMITS, LOWER_LIMITS, strict=True)]
        for joint, angle in zip(ARM_JOINTS, IK_REST, strict=True):
            self.client.resetJointState(self.body, joint, angle)
        joints, error = np.array(IK_REST), math.inf
        for attempt in range(iterations):
            null_space = attempt < iterations // 3  # first pull towards the rest pose, then refine
            kwargs = dict(lowerLimits=[*LOWER_LIMITS, 0, 0], upperLimits=[*UPPER_LIMITS, 0.04, 0.04],
                          jointRanges=[*ranges, 0.04, 0.04], restPoses=[*IK_REST, 0.04, 0.04]) if null_space else {}
            solution = self.client.calculateInverseKinematics(self.body, TOOL_LINK, list(position), list(orientation),
                                                              maxNumIterations=100, residualThreshold=1e-6, **kwargs)
            joints = np.clip(np.array(solution[:7]), LOWER_LIMITS, UPPER_LIMITS)
            for joint, angle in zip(ARM_JOINTS, joints, strict=True):
                self.client.resetJointState(self.body, joint, float(angle))
            error = float(np.linalg.norm(self.tool_pose()[0] - position))
            if not null_space and error < tolerance:
                break
        for joint, (angle, velocity) in zip(ARM_JOINTS, saved, strict=True):
            self.client.resetJointState(self.body, joint, angle, velocity)
        return joints, error

    # -- controlled motion ----------------------------------------------------------------------
    def _hold(self, joints: np.ndarray) -> None:
        self.client.setJointMotorControlArray(self.body, ARM_JOINTS, self.client.POSITION_CONTROL,
                                              targetPositions=list(joints), forces=list(ARM_FORCES),
                                              positionGains=[ARM_POSITION_GAIN / self.sim.substeps] * 7,
                                              velocityGains=[1.0] * 7)
        if self._gripping:
            return  # FingerPress sets the finger drives before every sub-step
        for finger in FINGER_JOINTS:
            self.client.setJointMotorControl2(self.body, finger, self.client.POSITION_CONTROL,
                                              targetPosition=self._finger_target, force=self.finger_force,
                                              maxVelocity=FINGER_SPEED)

    @property
    def _gripping(self) -> bool:
        """Whether the fingers are under force control: from a close until they are next set."""
        return self._press.active

    def _set_gripping(self, gripping: bool) -> None:
        """Switch the fingers' force control on (from a close) or off, with the sub-steps it needs."""
        if gripping:
            self._press.start(GRIP_SUBSTEPS)
        else:
            self._press.stop()
        self.sim.set_substeps(GRIP_SUBSTEPS if gripping else 1)

    def _press_fingers(self) -> None:
        """Before every sub-step: while gripping, :class:`FingerPress` drives the fingers; once
        they are shut (they hold nothing) the motors hold them there instead."""
        if self._gripping and self.finger_opening() < SHUT_OPENING:
            self._set_gripping(False)
            self._finger_target = 0.0
            self._hold(self.joint_positions())
        if self._gripping:
            self._press.apply()

    def move_tool(self, position: np.ndarray, orientation: tuple[float, ...], max_steps: int = 400,
                  waypoint_spacing: float = 0.01, tolerance: float = 0.004, steps_per_waypoint: int = 6,
                  force_limit: float | None = None) -> MoveResult:
        """Move the tool along a straight line to ``position`` under physics, within ``max_steps``.

        The tool advances ``waypoint_spacing`` metres every ``steps_per_waypoint`` physics steps
        (at 240 Hz, 1 cm per 6 steps is 0.4 m/s).

        :param force_limit: newtons; a guarded move checks the contact force on the arm and hand
            after every physics step and stops where it passes the limit, holding that pose, as
            the Panda's collision reflex does. ``None``: unguarded.
        :return: ``reached`` is False where the budget ran out first (blocked or unreachable) or
            the guard stopped the move (then ``stopped_by_contact``).
        """
        start = self.tool_pose()[0]
        goal = np.asarray(position, dtype=np.float64)
        count = max(1, math.ceil(np.linalg.norm(goal - start) / waypoint_spacing))
        guard = Guard(self, force_limit)
        for k in range(1, count + 1):
            if guard.steps >= max_steps:
                break
            self._hold_tool(start + (goal - start) * k / count, orientation)
            if guard.step(min(steps_per_waypoint, max_steps - guard.steps)):
                return guard.result(goal)
        while guard.steps < max_steps and np.linalg.norm(self.tool_pose()[0] - goal) >= tolerance:
            self._hold_tool(goal, orientation)
            if guard.step(min(4, max_steps - guard.steps)):
                return guard.result(goal)
        return guard.result(goal, tolerance)

    def _hold_tool(self, position: np.ndarray, orientation: tuple[float, ...]) -> None:
        """Servo the arm towards the joints that put the tool at ``position`` (one IK solve)."""
        joints = self.client.calculateInverseKinematics(self.body, TOOL_LINK, list(position), list(orientation),
                                                        maxNumIterations=50, residualThreshold=1e-5)
        self._hold(np.array(joints[:7]))

    def stop(self) -> None:
        """Hold the arm where it is now (the collision reflex): its targets become its current joints."""
        self._hold(self.joint_positions())

    def set_fingers(self, opening: float) -> None:
        """Put both fingers at ``opening`` (metres between the pads) instantly and hold them there
        under position control (free space only: the arm is moved nowhere)."""
        self._set_gripping(False)
        self._finger_target = float(np.clip(opening / 2.0, 0.0, FINGER_OPEN))
        for finger in FINGER_JOINTS:
            self.client.resetJointState(self.body, finger, self._finger_target)
        self._hold(self.joint_positions())

    def close_gripper(self, max_steps: int = 400) -> GripResult:
        """Close the fingers as the Franka Hand grasps, within ``max_steps`` physics steps.

        1. In free space the fingers move kinematically up to :data:`FINGER_MARGIN` from the first
           body they would meet (no physics step: nothing is touched).
        2. Under physics they close, coupled, at :data:`FINGER_SPEED` (a velocity-limited motor of
           at most ``finger_force``), until both pads touch one body, they stall or they are shut.
        3. Then each finger presses with ``finger_force`` (force control, as the hand's grasp
           does; it lasts through the lift until the fingers are next set) until both have been
           still for :data:`GRIP_SETTLE_STEPS` steps.

        Contacts are read after every physics step: the result's penetration and peak force.
        """
        self._advance_fingers_freely()
        self._finger_target = 0.0
        self._hold(self.joint_positions())
        with self.sim.solver_iterations(GRIP_SOLVER_ITERATIONS):
            return self._close_under_physics(max_steps)

    def _close_under_physics(self, max_steps: int) -> GripResult:
        watch = _GripWatch(self)
        while watch.steps < max_steps and not (watch.both_touch or watch.still >= GRIP_SETTLE_STEPS):
            watch.step()
        if not watch.shut and watch.steps < max_steps:
            self._set_gripping(True)
            self._hold(self.joint_positions())
            watch.still = 0
            while watch.steps < max_steps and self._gripping and (watch.still < GRIP_SETTLE_STEPS
                                                                  or not self._press.ramped):
                watch.step()
        return GripResult(watch.steps, self.finger_opening(), watch.penetration, watch.peak_force)

    def _advance_fingers_freely(self, max_iterations: int = 24) -> None:
        """Close both fingers kinematically until one is :data:`FINGER_MARGIN` from an object (the
        table lies below the fingertips, which move level: it is not counted)."""
        opening = float(self.client.getJointState(self.body, FINGER_JOINTS[0])[0])
        axis = self._hand_axis()
        for _ in range(max_iterations):
            room = min(self._clearance((finger,), direction, search=opening, include_table=False)
                       for finger, direction in zip(FINGER_JOINTS, (-axis, axis), strict=True))
            move = opening if room >= opening else min(room - FINGER_MARGIN, 0.01)  # nothing to meet: shut
            if move <= 1e-4:
                break
            opening = max(opening - move, 0.0)
            for finger in FINGER_JOINTS:
                self.client.resetJointState(self.body, finger, opening)
            if opening == 0.0:
                break

    def move_tool_freely(self, position: np.ndarray, orientation: tuple[float, ...], margin: float = MOTION_MARGIN,
                         max_iterations: int = 40) -> bool:
        """Teleport the tool along the straight line to ``position`` until any part of the robot is
        ``margin`` metres from the next body on its way (no physics step: nothing is touched).

        The arm is set by IK at each advance and held where it stops, so a physics motion can go on
        from there. :return: whether it reached the goal.
        """
        goal = np.asarray(position, dtype=np.float64)
        for _ in range(max_iterations):
            here = self.tool_pose()[0]
            remaining = float(np.linalg.norm(goal - here))
            if remaining < 5e-4:
                return True
            direction = (goal - here) / remaining
            room = self._clearance(None, direction, search=remaining + margin)
            move = min(room - margin, remaining, 0.05)
            if move <= 1e-4:
                return False
            joints = self.client.calculateInverseKinematics(self.body, TOOL_LINK, list(here + direction * move),
                                                            list(orientation), maxNumIterations=50,
                                                            residualThreshold=1e-5)
            self.set_joints(np.clip(np.array(joints[:7]), LOWER_LIMITS, UPPER_LIMITS))
        return bool(np.linalg.norm(goal - self.tool_pose()[0]) < 1e-3)


class _GripWatch:
    """Steps physics during a close, one step at a time, recording what the pads meet."""

    def __init__(self, robot: Panda) -> None:
        self.robot = robot
        self.steps = self.still = 0
        self.penetration = self.peak_force = 0.0
        self.both_touch = self.shut = False

    def step(self) -> None:
        robot = self.robot
        robot.sim.step(1)
        self.steps += 1
        touching = []
        for finger in FINGER_JOINTS:
            bodies, force, depth = robot._finger_touch(finger)
            touching.append(bodies)
            self.penetration, self.peak_force = max(self.penetration, depth), max(self.peak_force, force)
        self.both_touch = bool(touching[0] & touching[1])  # one body between the pads
        states = robot.client.getJointStates(robot.body, FINGER_JOINTS)
        self.shut = sum(state[0] for state in states) < SHUT_OPENING
        moving = max(abs(state[1]) for state in states) >= 0.1 * FINGER_SPEED
        self.still = 0 if moving and not self.shut else self.still + 1
