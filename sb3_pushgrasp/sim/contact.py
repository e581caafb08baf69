"""The one set of contact constants (docs/design.md §4a): how the hand stops, grips, and what objects weigh.

Each value is a field of :class:`ContactModel` with its source; a :class:`~sb3_pushgrasp.sim.tabletop.Tabletop`
and the env take a ``ContactModel`` (or a dict of its fields) so every one of them is settable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

__all__ = ["DEFAULT_CONTACT", "ContactModel"]


@dataclass(frozen=True)
class ContactModel:
    """Physical constants of the hand, the objects and their contacts.

    :param descent_force_limit: newtons. A grasp or push descent stops when the contact force on
        the arm and hand exceeds it, and a grasp then closes where the hand stopped. 20 N is the
        Franka Panda's default Cartesian collision threshold (``franka_control``'s default
        collision behaviour sets 20 N for x, y and z), the force at which a real Panda's reflex
        stops it.
    :param push_force_limit: newtons. The push stroke stops when the contact force exceeds it. A
        stroke is meant to press on objects, so it gets twice the descent limit: moving one or a few
        wooden blocks takes well under 10 N, a wall of blocks jammed against each other far more.
    :param grip_force: newtons per finger: the Franka Hand's continuous grasping force (70 N; 140 N peak).
    :param density: kg/m³ of every object (mass = volume × density, for catalogue shapes and files
        alike). 600 is mid-range for wood (pine about 500, beech about 700).
    :param lateral_friction: sliding friction coefficient of objects (PyBullet multiplies it with
        the table's 0.6 and the fingers' 1.5).
    :param rolling_friction: rolling friction coefficient of objects (PyBullet combines it with the
        other body's sliding friction: against the table, 0.6 × this). With 0.005 a 4 cm cylinder
        lying on its side and set rolling at 0.3 m/s (faster than a push stroke leaves it) stops
        within about 5 cm; the earlier 0.0001 let it roll 1.6 m, off the table.
    :param spinning_friction: spinning (torsional) friction coefficient of objects, combined the
        same way; it also gives a grip its resistance to the held object turning between the fingers.
    """

    descent_force_limit: float = 20.0
    push_force_limit: float = 40.0
    grip_force: float = 70.0
    density: float = 600.0
    lateral_friction: float = 0.8
    rolling_friction: float = 0.005
    spinning_friction: float = 0.002

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"contact {field.name} must be a finite number >= 0, got {value!r}")
        for name in ("descent_force_limit", "push_force_limit", "grip_force", "density"):
            if getattr(self, name) <= 0:
                raise ValueError(f"contact {name} must be > 0, got {getattr(self, name)!r}")

    @classmethod
    def from_value(cls, value: ContactModel | dict[str, Any] | None) -> ContactModel:
        """A ``ContactModel`` from itself, a dict of its fields (e.g. an env keyword from YAML), or None (defaults)."""
        if value is None:
            return DEFAULT_CONTACT
        if isinstance(value, ContactModel):
            return value
        if isinstance(value, dict):
            allowed = {f.name for f in fields(cls)}
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise ValueError(f"unknown contact settings {unknown}; allowed: {', '.join(sorted(allowed))}")
            return cls(**value)
        raise ValueError(f"contact must be a ContactModel, a dict of its fields or None, got {value!r}")


DEFAULT_CONTACT = ContactModel()
