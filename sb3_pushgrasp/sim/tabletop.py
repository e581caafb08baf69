"""The physical world of the paper in one object: simulator, Panda, camera rig, heightmap grid."""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import nullcontext

import numpy as np

from sb3_pushgrasp.sim.cameras import CameraConfig, CameraImage, capture_heightmap, make_rig
from sb3_pushgrasp.sim.contact import ContactModel
from sb3_pushgrasp.sim.objects import create_object
from sb3_pushgrasp.sim.panda import Panda
from sb3_pushgrasp.sim.scenes import SceneBuild, SceneSpec, place_scene
from sb3_pushgrasp.sim.simulator import Simulator
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, Heightmap, HeightmapGrid, WorkspaceBounds

__all__ = ["Tabletop"]


class Tabletop:
    """A Panda over a table with a camera rig looking at the workspace.

    :param cameras: rig name (``"dual"``, ``"single"``, ``"top"``) or a list of ``CameraConfig``.
    :param heightmap_size: heightmap pixels per side.
    :param camera_image_size: ``(width, height)`` for a named rig.
    :param mode: simulator mode, ``"direct"`` or ``"gui"``.
    :param contact: the contact constants (force limits, grip force, density, friction) as a
        :class:`ContactModel`, a dict of its fields, or None for the defaults.
    """

    def __init__(self, cameras: str | Sequence[CameraConfig] = "dual", heightmap_size: int = 224,
                 camera_image_size: tuple[int, int] = (640, 480), bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                 mode: str = "direct", contact: ContactModel | dict | None = None) -> None:
        self.contact = ContactModel.from_value(contact)
        if isinstance(cameras, str):
            self.cameras = make_rig(cameras, bounds, camera_image_size)
        else:
            self.cameras = list(cameras)
            if not self.cameras or not all(isinstance(c, CameraConfig) for c in self.cameras):
                raise ValueError(f"cameras must be a rig name or a non-empty list of CameraConfig, got {cameras!r}")
        self.bounds = bounds
        self.grid = HeightmapGrid(bounds, heightmap_size)
        self.sim = Simulator(mode)
        self.robot = self._new_robot()

    def load_scene(self, spec: SceneSpec) -> list[str]:
        """Rebuild the world with ``spec``, settled, arm at home; names of the objects kept.

        The world is rebuilt from nothing, so a spec always gives the same scene.
        """
        return self.place_scene(spec).kept

    def place_scene(self, spec: SceneSpec) -> SceneBuild:
        """:meth:`load_scene`, reporting the objects dropped (outside the workspace, below the
        table, above its top, or fallen out while settling) and why."""
        self.sim.reset()
        self.robot = self._new_robot()
        return place_scene(self.sim, spec, self.bounds, contact=self.contact)

    def add_object(self, name: str, shape: str, x: float, y: float, yaw: float = 0.0) -> int:
        """Put a catalogue shape or object file on the table at world ``(x, y)`` (metres), turned
        ``yaw`` radians about z, with this world's contact model, and let it settle; its body id."""
        orientation = np.array(self.sim.client.getQuaternionFromEuler([0.0, 0.0, yaw]))
        body = create_object(self.sim.client, shape, np.array([x, y, 0.0005]), orientation, contact=self.contact)
        self.sim.add_body(name, body, is_object=True)
        self.sim.settle(max_steps=240)
        return body

    def _new_robot(self) -> Panda:
        return Panda(self.sim, finger_force=self.contact.grip_force)

    def observe(self, rng: np.random.Generator | None = None, hide_robot: bool = True) -> tuple[Heightmap, list[CameraImage]]:
        """Capture every camera and fuse: the heightmap and the raw images.

        :param hide_robot: render without the arm. At home it is out of the cameras' view of the
            workspace (a test pins this), so hiding changes no heightmap pixel and halves render time.
        """
        with self.robot.hidden() if hide_robot else nullcontext():
            return capture_heightmap(self.sim, self.cameras, self.grid, rng)

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> Tabletop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
