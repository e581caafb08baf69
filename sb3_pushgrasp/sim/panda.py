"""Franka Panda arm and hand from ``pybullet_data``: IK moves and gripper, each with a step budget."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT
from sb3_pushgrasp.sim.simulator import Simulator

__all__ = ["MoveResult", "Panda"]

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TOOL_LINK = 11  # panda_grasptarget: between the fingertips, 10.5 cm below the hand flange
LOWER_LIMITS = (-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671)
UPPER_LIMITS = (2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671)
ARM_FORCES = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
# Folded back over the base: the arm stays out of both cameras' view of the workspace.
HOME_JOINTS = (0.0, -1.3, 0.0, -2.9, 0.0, 1.65, math.pi / 4)
# Rest pose for IK null space: elbow up, hand pointing down.
IK_REST = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, math.pi / 4)
FINGER_OPEN = 0.04  # metres per finger


@dataclass(frozen=True)
class MoveResult:
    """Outcome of a bounded motion.

    :param reached: the tool ended within tolerance of the goal.
    :param steps: physics steps used.
    :param error: final distance to the goal, metres.
    :param stopped_by_contact: a guarded move stopped because the contact force passed its limit.
    :param peak_force: largest contact force on the arm and hand seen during a guarded move, newtons
        (0 for an unguarded move, which does not measure it).
    """

    reached: bool
    steps: int
    error: float
    stopped_by_contact: bool = False
    peak_force: float = 0.0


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
    """

    def __init__(self, sim: Simulator, base_position: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 finger_force: float = DEFAULT_CONTACT.grip_force, name: str = "panda") -> None:
        self.sim = sim
        self.client = sim.client
        self.name = name
        self.finger_force = finger_force
        # No self-collision: the arm only moves vertically over the table, and the checks cost physics time.
        self.body = self.client.loadURDF("franka_panda/panda.urdf", basePosition=base_position, useFixedBase=True)
        sim.add_body(name, self.body)
        for finger in FINGER_JOINTS:
            self.client.changeDynamics(self.body, finger, lateralFriction=1.5, spinningFriction=0.01)
        self._finger_target = FINGER_OPEN
        self._colors = {shape[1]: shape[7] for shape in self.client.getVisualShapeData(self.body)}
        self.home()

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

    def finger_bodies_in_contact(self) -> set[int]:
        """Ids of bodies touching either finger."""
        touching: set[int] = set()
        for finger in FINGER_JOINTS:
            for contact in self.client.getContactPoints(bodyA=self.body, linkIndexA=finger):
                touching.add(contact[2])
        return touching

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
                                              positionGains=[0.3] * 7, velocityGains=[1.0] * 7)
        self.client.setJointMotorControlArray(self.body, FINGER_JOINTS, self.client.POSITION_CONTROL,
                                              targetPositions=[self._finger_target] * 2,
                                              forces=[self.finger_force] * 2)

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
        guard = _Guard(self, force_limit)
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

    def set_gripper(self, opening: float, max_steps: int = 120, settle_velocity: float = 0.002) -> int:
        """Drive both fingers towards ``opening`` (metres between fingers) until they stop; steps used."""
        self._finger_target = float(np.clip(opening / 2.0, 0.0, FINGER_OPEN))
        arm = self.client.getJointStates(self.body, ARM_JOINTS)
        # Keep the arm's current targets: hold where it is.
        self._hold(np.array([s[0] for s in arm]))
        steps = 0
        while steps < max_steps:
            self.sim.step(4)
            steps += 4
            velocities = [abs(s[1]) for s in self.client.getJointStates(self.body, FINGER_JOINTS)]
            if steps >= 12 and max(velocities) < settle_velocity:
                break
        return steps

    def open_gripper(self, max_steps: int = 120) -> int:
        return self.set_gripper(2 * FINGER_OPEN, max_steps)

    def close_gripper(self, max_steps: int = 160) -> int:
        return self.set_gripper(0.0, max_steps)


class _Guard:
    """Steps physics for one move, watching the contact force where a limit is set."""

    def __init__(self, robot: Panda, force_limit: float | None) -> None:
        if force_limit is not None and not (math.isfinite(force_limit) and force_limit > 0):
            raise ValueError(f"force_limit must be a positive number of newtons or None, got {force_limit!r}")
        self.robot = robot
        self.force_limit = force_limit
        self.steps = 0
        self.peak = 0.0
        self.tripped = False

    def step(self, count: int) -> bool:
        """Advance ``count`` steps (fewer where the guard trips); True once it has tripped."""
        if self.force_limit is None:
            self.robot.sim.step(count)
            self.steps += count
            return False
        for _ in range(count):
            self.robot.sim.step(1)
            self.steps += 1
            force = self.robot.contact_force()
            self.peak = max(self.peak, force)
            if force > self.force_limit:
                self.robot.stop()
                self.tripped = True
                return True
        return False

    def result(self, goal: np.ndarray, tolerance: float = 0.0) -> MoveResult:
        error = float(np.linalg.norm(self.robot.tool_pose()[0] - goal))
        reached = not self.tripped and error < tolerance
        return MoveResult(reached, self.steps, error, self.tripped, self.peak)
