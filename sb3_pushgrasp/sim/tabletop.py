"""The physical world of the paper in one object: simulator, Panda, camera rig, heightmap grid."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from sb3_pushgrasp.sim.cameras import CameraConfig, CameraImage, capture, capture_heightmap, make_rig
from sb3_pushgrasp.sim.contact import ContactModel
from sb3_pushgrasp.sim.objects import create_object
from sb3_pushgrasp.sim.panda import Panda
from sb3_pushgrasp.sim.placement import place_scene, remove_objects_outside
from sb3_pushgrasp.sim.primitives import grasp, push
from sb3_pushgrasp.sim.scene_spec import SceneBuild, SceneSpec
from sb3_pushgrasp.sim.simulator import TABLE_COLOR, SavedState, Simulator
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, Heightmap, HeightmapGrid, WorkspaceBounds

__all__ = ["PRIMITIVES", "ActionOutcome", "Tabletop"]

PATCH_MARGIN = 0.02  # metres of table drawn around the workspace for the cameras
PRIMITIVES = ("push", "grasp")
SETTLE_STEPS = 240  # physics budget for the scene to come to rest after an action


@dataclass(frozen=True)
class ActionOutcome:
    """What one primitive did to the table (docs/design.md §10).

    :param executed: the motion was carried out (False: out of reach or blocked before it began).
    :param grasp_success: for a grasp, whether an object was held after the lift (it is then
        removed); None for a push.
    :param grasped_object: the simulator name of the object grasped, or None.
    :param objects_out: names of the objects that left the workspace during the action and its
        settling (removed from the table).
    :param reason: why a primitive failed or stopped short ("" where it did what it set out to).
    """

    executed: bool
    grasp_success: bool | None
    grasped_object: str | None
    objects_out: tuple[str, ...]
    reason: str = ""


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
        orientation = self.sim.yaw_quaternion(yaw)
        body = create_object(self.sim.client, shape, np.array([x, y, 0.0005]), orientation, contact=self.contact)
        self.sim.add_body(name, body, is_object=True)
        self.sim.settle(max_steps=240)
        return body

    def execute(self, primitive: str, x: float, y: float, z: float, angle: float,
                push_distance: float = 0.05) -> ActionOutcome:
        """Run one primitive at world ``(x, y, z)`` (metres), let the table settle, remove what left
        the workspace. ``angle`` (radians, counter-clockwise from +x) is the fingers' closing
        direction for a grasp and the stroke direction for a push of ``push_distance`` metres."""
        if primitive == "grasp":
            grasped = grasp(self.robot, x, y, z, angle, self.bounds, contact=self.contact)
            success, name, executed, reason = grasped.success, grasped.object_name, grasped.executed, grasped.reason
        elif primitive == "push":
            pushed = push(self.robot, x, y, z, angle, push_distance, self.bounds, contact=self.contact)
            success, name, executed, reason = None, None, pushed.executed, pushed.reason
        else:
            raise ValueError(f"unknown primitive {primitive!r}; allowed: {', '.join(PRIMITIVES)}")
        self.sim.settle(max_steps=SETTLE_STEPS)
        out = tuple(remove_objects_outside(self.sim, self.bounds))
        return ActionOutcome(executed, success, name, out, reason)

    def save_state(self) -> SavedState:
        """The world now, restorable while no body leaves it (:meth:`Simulator.save_state`)."""
        return self.sim.save_state()

    def restore_state(self, saved: SavedState) -> None:
        """Back to ``saved``; ``ValueError`` where bodies have left the world since."""
        self.sim.restore_state(saved)

    def discard_state(self, saved: SavedState) -> None:
        self.sim.discard_state(saved)

    @property
    def object_names(self) -> list[str]:
        """Names of the objects on the table, in placement order."""
        return self.sim.object_names

    def object_under(self, x: float, y: float) -> str | None:
        """Name of the object seen from straight above world ``(x, y)`` (metres): the top one where
        objects lie on each other; None over bare table."""
        return self.sim.object_below(x, y, self.bounds.z[1], self.bounds.z[0] - 0.01)

    def snapshot(self, camera: CameraConfig) -> np.ndarray:
        """RGB ``(H, W, 3)`` uint8 of the whole table and the arm from ``camera`` (a picture for people)."""
        return capture(self.sim, camera).rgb

    def watching(self, watcher: Callable[[], None], every: int) -> contextlib.AbstractContextManager[None]:
        """Call ``watcher()`` every ``every`` physics steps inside the block (frames of a video)."""
        return self.sim.watching(watcher, every)

    def _new_robot_and_patch(self) -> None:
        self.robot = Panda(self.sim, finger_force=self.contact.grip_force, visuals=self.arm_visuals)
        self._patch = self._add_workspace_patch()

    def _add_workspace_patch(self) -> int:
        """A visual-only copy of the table top under the workspace (and :data:`PATCH_MARGIN`), hidden
        until :meth:`observe` draws it in place of the whole table; its body id."""
        (x0, x1), (y0, y1) = self.bounds.x, self.bounds.y
        x0, y0, x1, y1 = x0 - PATCH_MARGIN, y0 - PATCH_MARGIN, x1 + PATCH_MARGIN, y1 + PATCH_MARGIN
        corners = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]
        return self.sim.add_visual_quad(corners, (*TABLE_COLOR[:3], 0.0))

    @contextlib.contextmanager
    def _table_only_under_workspace(self) -> Iterator[None]:
        sim, table, hidden = self.sim, self.sim.body(self.sim.TABLE_NAME), (*TABLE_COLOR[:3], 0.0)
        sim.set_color(table, hidden)
        sim.set_color(self._patch, TABLE_COLOR)
        try:
            yield
        finally:
            sim.set_color(self._patch, hidden)
            sim.set_color(table, TABLE_COLOR)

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
