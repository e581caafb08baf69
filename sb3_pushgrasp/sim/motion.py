"""What a bounded motion reports, and the guard that steps physics under a contact-force limit."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sb3_pushgrasp.sim.simulator import Simulator

__all__ = ["GripResult", "Guard", "GuardedArm", "MoveResult"]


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


@dataclass(frozen=True)
class GripResult:
    """Outcome of a close of the fingers.

    :param steps: physics steps used (the kinematic part up to the first contact takes none).
    :param opening: distance between the finger pads at the end, metres.
    :param penetration: deepest penetration of a finger pad into another body seen after any
        physics step of the close, metres (>= 0).
    :param peak_force: largest total normal force on one finger seen after any physics step, newtons.
    """

    steps: int
    opening: float
    penetration: float = 0.0
    peak_force: float = 0.0


class GuardedArm(Protocol):
    """What :class:`Guard` needs of an arm (a :class:`~sb3_pushgrasp.sim.panda.Panda`)."""

    sim: Simulator

    def contact_force(self) -> float: ...

    def stop(self) -> None: ...

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]: ...


class Guard:
    """Steps physics for one move, watching the contact force where a limit is set."""

    def __init__(self, robot: GuardedArm, force_limit: float | None) -> None:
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
