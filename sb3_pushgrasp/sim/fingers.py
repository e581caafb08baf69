"""The Franka Hand's grasp force: each finger presses with a set force, never faster than the hand.

A real Franka Hand grasps under force control, its fingers driven through a gear that never turns
faster than :data:`~sb3_pushgrasp.sim.hand.FINGER_SPEED`. Bare force on a 0.1 kg finger has no
such limit: where the pads slip off an edge, 70 N snaps the finger shut within one 1/240 s step
(up to 2.9 m/s) and squeezes the object out like a seed. :class:`FingerPress` therefore presses
with bare force (which sinks no pad into a body, where a motor pressing on it does) and brakes a
finger that closes faster than :data:`FINGER_CAP_SPEED` with its motor, at :data:`FINGER_SPEED`,
until it stalls again; the press runs on :data:`GRIP_SUBSTEPS` sub-steps a physics step, so the
brake meets a slip within 1/960 s.
"""

from __future__ import annotations

from sb3_pushgrasp.sim.hand import FINGER_SPEED

__all__ = ["FINGER_CAP_SPEED", "GRIP_RAMP_STEPS", "GRIP_SUBSTEPS", "FingerPress"]

GRIP_RAMP_STEPS = 24  # the grip force rises to its full value over this many physics steps (100 ms)
GRIP_SUBSTEPS = 4  # sub-steps a physics step while the fingers press
FINGER_CAP_SPEED = 2 * FINGER_SPEED  # m/s: a finger closing faster is braked to FINGER_SPEED
STALL_SPEED = 0.1 * FINGER_SPEED  # m/s: a braked finger this slow has met something; bare force again


class FingerPress:
    """Force control of the hand's two finger joints while they grasp.

    :param client: the PyBullet client of the hand's simulator.
    :param body: the robot's body id.
    :param joints: the two finger joints (prismatic; positive opens).
    :param force: pressing force per finger, newtons.
    """

    def __init__(self, client: object, body: int, joints: tuple[int, int], force: float) -> None:
        self.client, self.body, self.joints, self.force = client, body, joints, force
        self.active = False
        self._substeps = 1
        self._substeps_pressed = 0
        self._braking = dict.fromkeys(joints, False)

    def start(self, substeps: int) -> None:
        """Begin pressing, :meth:`apply` to be called ``substeps`` times a physics step (the force
        ramps up from zero over :data:`GRIP_RAMP_STEPS` steps)."""
        self.active, self._substeps, self._substeps_pressed = True, substeps, 0
        self._braking = dict.fromkeys(self.joints, False)

    def stop(self) -> None:
        self.active = False

    @property
    def ramped(self) -> bool:
        """Whether the force has reached its full value."""
        return self._substeps_pressed >= GRIP_RAMP_STEPS * self._substeps

    def apply(self) -> None:
        """Set each finger's drive for the next sub-step: bare inward force, ramped, or the braking
        motor for a finger closing too fast."""
        client = self.client
        self._substeps_pressed += 1
        force = self.force * min(1.0, self._substeps_pressed / (GRIP_RAMP_STEPS * self._substeps))
        for joint, state in zip(self.joints, client.getJointStates(self.body, self.joints), strict=True):
            closing_speed = -state[1]
            if closing_speed > FINGER_CAP_SPEED:
                self._braking[joint] = True
            elif closing_speed < STALL_SPEED:
                self._braking[joint] = False
            if self._braking[joint]:
                client.setJointMotorControl2(self.body, joint, client.VELOCITY_CONTROL,
                                             targetVelocity=-FINGER_SPEED, force=self.force)
            else:
                client.setJointMotorControl2(self.body, joint, client.VELOCITY_CONTROL, force=0.0)
                client.setJointMotorControl2(self.body, joint, client.TORQUE_CONTROL, force=-force)
