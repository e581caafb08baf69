"""The Franka Hand as simulated: box finger pads with rigid contacts, read from ``pybullet_data``.

``pybullet_data``'s ``franka_panda/panda.urdf`` gives each finger a convex hull of its mesh and a
*soft* contact (stiffness 30 000 N/m, damping 1000): at the hand's 70 N a body sinks 2.3 mm into
such a pad, and a fast finger passes into a block. :func:`panda_urdf` writes a copy whose fingers
collide as two boxes each (the pad at the tip and the finger above it, the hull's own extents) with
rigid contacts, everything else as shipped. The coupling of the fingers (the hand's rack and
pinion) and their speed are set where the robot is built (:class:`~sb3_pushgrasp.sim.panda.Panda`).
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from dataclasses import dataclass
from functools import cache

import pybullet_data

__all__ = ["FINGER_SPEED", "GRIP_FORCE_PEAK", "PAD", "UPPER_FINGER", "Box", "panda_urdf"]

FINGER_SPEED = 0.05  # m/s per finger: the Franka Hand's top speed
GRIP_FORCE_PEAK = 140.0  # newtons: the Franka Hand's peak grasping force, never to be passed


@dataclass(frozen=True)
class Box:
    """A collision box in a finger's frame (metres): ``centre`` and full ``size``. The left finger's
    inner face is its frame's ``y = 0`` plane, the finger reaches towards +y and down along +z."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]

    def urdf(self, flip: bool) -> str:
        """A ``<collision>`` element; ``flip`` turns it half a turn about z (the right finger, whose
        frame faces the other way: its box centre is mirrored in x and y, as the shipped ``rpy`` does)."""
        x, y, z = self.centre
        rpy = "0 0 3.14159265359" if flip else "0 0 0"  # a no-op for a box; kept to match the shipped origin
        centre = f"{-x if flip else x:.5f} {-y if flip else y:.5f} {z:.5f}"
        sx, sy, sz = self.size
        return (f'<collision><origin rpy="{rpy}" xyz="{centre}"/>'
                f'<geometry><box size="{sx:.5f} {sy:.5f} {sz:.5f}"/></geometry></collision>')


# The extents of the shipped collision hull: 21 mm wide, the tip's 19 mm pad 14 mm thick, the finger
# above it 24 mm thick and set back 2.5 mm from the pad's face.
PAD = Box(centre=(0.0, 0.007, 0.0445), size=(0.021, 0.014, 0.019))
UPPER_FINGER = Box(centre=(0.0, 0.0145, 0.0175), size=(0.021, 0.024, 0.035))

_FINGER_COLLISION = re.compile(r"<collision>\s*(<origin[^>]*/>\s*)?<geometry>\s*<mesh filename=\"package://meshes/"
                               r"collision/finger\.obj\"/>\s*</geometry>\s*<material[^>]*/>\s*</collision>")
_SOFT_CONTACT = re.compile(r"\s*<(stiffness|damping) value=\"[^\"]*\"/>")
_VISUAL = re.compile(r"\s*<visual>.*?</visual>", re.S)


def _hand_text(shipped: str, mesh_dir: str) -> str:
    """The shipped URDF with box pads, rigid finger contacts and absolute mesh paths."""
    pads = iter((False, True))

    def boxes(_: re.Match) -> str:
        flip = next(pads)
        return PAD.urdf(flip) + UPPER_FINGER.urdf(flip)

    text, count = _FINGER_COLLISION.subn(boxes, shipped)
    if count != 2:
        raise RuntimeError(f"pybullet_data's panda.urdf has {count} finger collision meshes where 2 were expected")
    text = _SOFT_CONTACT.sub("", text)
    return text.replace("package://meshes/", mesh_dir.rstrip("/") + "/")


@cache
def _urdf_text(visuals: bool) -> tuple[str, str]:
    """The rewritten URDF and the file name it goes by (its content's digest): read once a process."""
    root = os.path.join(pybullet_data.getDataPath(), "franka_panda")
    with open(os.path.join(root, "panda.urdf"), encoding="utf-8") as handle:
        text = _hand_text(handle.read(), os.path.join(root, "meshes"))
    if not visuals:
        text = _VISUAL.sub("", text)
    return text, f"sb3_pushgrasp_panda_{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf"


def panda_urdf(visuals: bool = True) -> str:
    """Path of the Panda URDF with the hand of this module, written once per content to the temp dir
    (and again where something removed it: every robot built asks).

    :param visuals: with the arm's visual meshes (9 MB of OBJ files: about 90 of the 110 ms a
        robot takes to load). Without them no camera sees the arm; its collisions are the same.
    """
    text, name = _urdf_text(visuals)
    path = os.path.join(tempfile.gettempdir(), name)
    if not os.path.exists(path):
        fd, scratch = tempfile.mkstemp(suffix=".urdf", dir=tempfile.gettempdir())
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(scratch, path)  # atomic: parallel workers never read half a file
    return path
