"""The physical world of the paper in one object: simulator, Panda, camera rig, heightmap grid."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import numpy as np

from sb3_pushgrasp.sim.cameras import CameraConfig, CameraImage, capture_heightmap, make_rig
from sb3_pushgrasp.sim.contact import ContactModel
from sb3_pushgrasp.sim.objects import create_object
from sb3_pushgrasp.sim.panda import Panda
from sb3_pushgrasp.sim.scenes import SceneBuild, SceneSpec, place_scene
from sb3_pushgrasp.sim.simulator import TABLE_COLOR, Simulator
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, Heightmap, HeightmapGrid, WorkspaceBounds

__all__ = ["Tabletop"]

PATCH_MARGIN = 0.02  # metres of table drawn around the workspace for the cameras


class Tabletop:
    """A Panda over a table with a camera rig looking at the workspace.

    :param cameras: rig name (``"dual"``, ``"single"``, ``"top"``) or a list of ``CameraConfig``.
    :param heightmap_size: heightmap pixels per side.
    :param camera_image_size: ``(width, height)`` for a named rig.
    :param mode: simulator mode, ``"direct"`` or ``"gui"``.
    :param contact: the contact constants (force limits, grip force, density, friction) as a
        :class:`ContactModel`, a dict of its fields, or None for the defaults.
    :param arm_visuals: load the arm's visual meshes. Without them the arm is invisible to every
        camera (the observation cameras hide it anyway) and each scene loads in about 25 ms, not 110.
    """

    def __init__(self, cameras: str | Sequence[CameraConfig] = "dual", heightmap_size: int = 224,
                 camera_image_size: tuple[int, int] = (640, 480), bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                 mode: str = "direct", contact: ContactModel | dict | None = None, arm_visuals: bool = True) -> None:
        self.contact = ContactModel.from_value(contact)
        self.arm_visuals = arm_visuals
        if isinstance(cameras, str):
            self.cameras = make_rig(cameras, bounds, camera_image_size)
        else:
            self.cameras = list(cameras)
            if not self.cameras or not all(isinstance(c, CameraConfig) for c in self.cameras):
                raise ValueError(f"cameras must be a rig name or a non-empty list of CameraConfig, got {cameras!r}")
        self.bounds = bounds
        self.grid = HeightmapGrid(bounds, heightmap_size)
        self.sim = Simulator(mode)
        self._new_robot_and_patch()

    def load_scene(self, spec: SceneSpec) -> list[str]:
        """Rebuild the world with ``spec``, settled, arm at home; names of the objects kept.

        The world is rebuilt from nothing, so a spec always gives the same scene.
        """
        return self.place_scene(spec).kept

    def place_scene(self, spec: SceneSpec) -> SceneBuild:
        """:meth:`load_scene`, reporting the objects dropped (outside the workspace, below the
        table, above its top, or fallen out while settling) and why."""
        self.sim.reset()
        self._new_robot_and_patch()
        return place_scene(self.sim, spec, self.bounds, contact=self.contact)

    def add_object(self, name: str, shape: str, x: float, y: float, yaw: float = 0.0) -> int:
        """Put a catalogue shape or object file on the table at world ``(x, y)`` (metres), turned
        ``yaw`` radians about z, with this world's contact model, and let it settle; its body id."""
        orientation = np.array(self.sim.client.getQuaternionFromEuler([0.0, 0.0, yaw]))
        body = create_object(self.sim.client, shape, np.array([x, y, 0.0005]), orientation, contact=self.contact)
        self.sim.add_body(name, body, is_object=True)
        self.sim.settle(max_steps=240)
        return body

    def _new_robot_and_patch(self) -> None:
        self.robot = Panda(self.sim, finger_force=self.contact.grip_force, visuals=self.arm_visuals)
        self._patch = self._add_workspace_patch()

    def _add_workspace_patch(self) -> int:
        """A visual-only copy of the table top under the workspace (and :data:`PATCH_MARGIN`), hidden
        until :meth:`observe` draws it in place of the whole table; its body id."""
        client, (x0, x1), (y0, y1) = self.sim.client, self.bounds.x, self.bounds.y
        x0, y0, x1, y1 = x0 - PATCH_MARGIN, y0 - PATCH_MARGIN, x1 + PATCH_MARGIN, y1 + PATCH_MARGIN
        corners = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]
        visual = client.createVisualShape(client.GEOM_MESH, vertices=corners, indices=[0, 1, 2, 0, 2, 3],
                                          normals=[[0.0, 0.0, 1.0]] * 4, rgbaColor=(*TABLE_COLOR[:3], 0.0))
        return client.createMultiBody(0, -1, visual)

    @contextlib.contextmanager
    def _table_only_under_workspace(self) -> Iterator[None]:
        client, table = self.sim.client, self.sim.body(self.sim.TABLE_NAME)
        client.changeVisualShape(table, -1, rgbaColor=(*TABLE_COLOR[:3], 0.0))
        client.changeVisualShape(self._patch, -1, rgbaColor=TABLE_COLOR)
        try:
            yield
        finally:
            client.changeVisualShape(self._patch, -1, rgbaColor=(*TABLE_COLOR[:3], 0.0))
            client.changeVisualShape(table, -1, rgbaColor=TABLE_COLOR)

    def observe(self, rng: np.random.Generator | None = None, hide_robot: bool = True,
                whole_table: bool = False) -> tuple[Heightmap, list[CameraImage]]:
        """Capture every camera and fuse: the heightmap and the raw images.

        TinyRenderer's cost grows with the pixels it draws, so by default it draws only what the
        heightmap can use (tests pin that the heightmap stays the same):

        :param hide_robot: render without the arm. At home it is out of the cameras' view of the
            workspace, so hiding changes no heightmap pixel and halves render time.
        :param whole_table: draw the whole table, not only its top under the workspace (a picture
            for people). A camera pixel beyond that patch sees no table; its ray, continued, ends
            outside the heightmap or below the table, where no point is kept. About 3x less time.
        """
        with contextlib.ExitStack() as stack:
            if hide_robot:
                stack.enter_context(self.robot.hidden())
            if not whole_table:
                stack.enter_context(self._table_only_under_workspace())
            return capture_heightmap(self.sim, self.cameras, self.grid, rng)

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> Tabletop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
