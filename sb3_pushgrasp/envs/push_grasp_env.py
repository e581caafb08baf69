"""PushGraspEnv: a Panda pushes and grasps blocks seen through fused RGB-D heightmaps.

``step()`` reads as the sequence of docs/design.md §10: decode, execute, settle, observe, measure.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_pushgrasp.actions import ActionCodec, DecodedAction
from sb3_pushgrasp.sim.cameras import CameraConfig
from sb3_pushgrasp.sim.catalogue import resolve_object_set
from sb3_pushgrasp.sim.contact import ContactModel
from sb3_pushgrasp.sim.primitives import GRASP_DEPTH, MIN_GRASP_Z
from sb3_pushgrasp.sim.scene_families import generate_scene
from sb3_pushgrasp.sim.scene_spec import SceneSpec, object_shape
from sb3_pushgrasp.sim.simulator import SavedState, display_problem
from sb3_pushgrasp.sim.tabletop import ActionOutcome, Tabletop
from sb3_pushgrasp.vision.change import change_threshold_pixels, changed_pixels
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, OCCUPIED_HEIGHT, Heightmap, WorkspaceBounds

__all__ = ["EnvState", "PushGraspEnv", "change_threshold_pixels", "changed_pixels"]  # the change criterion: vision.change

PUSH_CLEARANCE = 0.01  # push this far above the local support surface, metres
RENDER_SIZE = (480, 360)


@dataclass(frozen=True)
class EnvState:
    """An episode as :meth:`PushGraspEnv.save_state` found it: the world's saved physics, the
    env's counters ``(placed, grasped, out, steps, no_change, episode_limit)`` and its heightmap."""

    world: SavedState
    counters: tuple[int, int, int, int, int, int]
    heightmap: Heightmap


class PushGraspEnv(gym.Env):
    """Clutter on a table, a Panda that pushes or grasps at a heightmap pixel and angle.

    ``reset(options={"scene": spec})`` plays a given :class:`~sb3_pushgrasp.sim.scenes.SceneSpec`.

    Observation: ``Dict(color=Box(0, 255, (3, S, S), uint8), height=Box(0, z_max, (1, S, S)))``,
    heights in metres above the table, 0 where no camera saw. Action: ``Discrete(P * R * S * S)``
    in :class:`~sb3_pushgrasp.actions.ActionCodec` order. Reward: 1 for a successful grasp that lost no
    object out of the workspace, else 0
    (wrap with :class:`~sb3_pushgrasp.envs.wrappers.PiecewiseReward` for the paper's reward).

    :param heightmap_size: S, heightmap pixels per side (224: 2 mm, 112: 4 mm).
    :param num_rotations: R, push / grasp angles ``2 pi r / R``.
    :param primitives: ``("push", "grasp")`` or ``("grasp",)``.
    :param cameras: ``"dual"``, ``"single"`` or a list of :class:`CameraConfig`.
    :param camera_image_size: ``(width, height)`` of each camera of a named rig.
    :param scenario: a scene family of the one registry,
        :data:`~sb3_pushgrasp.sim.scene_families.SCENE_FAMILIES` (``"random"``, ``"gathering"``,
        ``"covering"``, ``"packed"``, ``"challenging"``: a jittered file of the shipped suite per
        episode, ``"slot"``: bars packed between two fixed rails, that need a push), a blend like
        ``"random:3,slot:1"``, a mix like ``"3U+3K"`` or a scene file (:func:`~sb3_pushgrasp.sim.scene_families.scene_family`).
    :param num_objects: objects placed per episode for the generated scenarios.
    :param object_set: shape names or object files to draw from, or one string: a shape, a file or a
        named set (``"known"``, ``"novel"``, ``"all"``); default: the known shapes.
    :param push_distance: push length, metres.
    :param max_steps: actions per episode before truncation (default: 5 per placed object).
    :param max_no_change: truncate after this many consecutive actions that changed nothing.
    :param render_mode: ``None``, ``"rgb_array"`` (an oblique view for videos) or ``"human"`` (PyBullet's
        GUI; where no display can be had, headless with a warning, never a hang).
    :param height_dtype: ``"float32"`` or ``"float16"`` for the height observation.
    :param contact: contact constants (docs/design.md §4a): a :class:`~sb3_pushgrasp.sim.contact.ContactModel`,
        a dict of its fields (``descent_force_limit``, ``push_force_limit``, ``grip_force``,
        ``density``, friction), or None for the defaults.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 2}  # noqa: RUF012

    def __init__(
        self,
        heightmap_size: int = 224,
        num_rotations: int = 16,
        primitives: Sequence[str] = ("push", "grasp"),
        cameras: str | Sequence[CameraConfig] = "dual",
        camera_image_size: tuple[int, int] = (640, 480),
        scenario: str = "random",
        num_objects: int = 10,
        object_set: str | Sequence[str] | None = None,
        push_distance: float = 0.05,
        max_steps: int | None = None,
        max_no_change: int = 10,
        render_mode: str | None = None,
        height_dtype: str = "float32",
        bounds: WorkspaceBounds = DEFAULT_BOUNDS,
        contact: ContactModel | dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"unknown render_mode {render_mode!r}; allowed: None, 'rgb_array', 'human'")
        if isinstance(cameras, str) and cameras not in ("dual", "single"):
            raise ValueError(f"unknown camera rig {cameras!r}; allowed: 'dual', 'single', or a list of CameraConfig")
        if height_dtype not in ("float32", "float16"):
            raise ValueError(f"height_dtype must be 'float32' or 'float16', got {height_dtype!r}")
        for name, value in (("max_no_change", max_no_change), ("max_steps", max_steps)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise ValueError(f"{name} must be a positive integer or None, got {value!r}")
        if not (isinstance(push_distance, (int, float)) and 0 < push_distance <= 0.3):
            raise ValueError(f"push_distance must be in (0, 0.3] m, got {push_distance!r}")
        self.codec = ActionCodec(primitives, num_rotations, heightmap_size, heightmap_size)
        # Checks scenario and object names now rather than at the first reset.
        generate_scene(scenario, np.random.default_rng(0), num_objects, object_set, bounds)
        self.scenario = scenario
        self.num_objects = num_objects
        self.object_set = resolve_object_set(object_set)
        self.push_distance = float(push_distance)
        self.max_steps = max_steps
        self.max_no_change = max_no_change
        self.render_mode = render_mode
        self.change_threshold = change_threshold_pixels(heightmap_size)
        # The observation cameras never see the arm: its visual meshes load only where a render shows it.
        self.world = Tabletop(cameras, heightmap_size, camera_image_size, bounds, mode=self._sim_mode(render_mode),
                              contact=contact, arm_visuals=render_mode is not None)
        size, z_range = heightmap_size, bounds.z[1] - bounds.z[0]
        self.observation_space = spaces.Dict({
            "color": spaces.Box(0, 255, (3, size, size), np.uint8),
            "height": spaces.Box(0.0, z_range, (1, size, size), np.dtype(height_dtype)),
        })
        self.action_space = spaces.Discrete(self.codec.n)
        self._height_dtype = np.dtype(height_dtype)
        self._heightmap: Heightmap | None = None
        self._episode_limit = 0
        self._placed = self._grasped = self._out = self._steps = self._no_change = 0
        self._scene = ""
        self._closed = False
        self._episode_start_state: dict[str, Any] | None = None

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        self._require_open()
        super().reset(seed=seed)
        self._episode_start_state = copy.deepcopy(self.np_random.bit_generator.state)
        spec = (options or {}).get("scene")
        given = spec is not None
        if spec is None:
            spec = generate_scene(self.scenario, self.np_random, self.num_objects, self.object_set, self.world.bounds)
        elif not isinstance(spec, SceneSpec):
            raise ValueError(f"options['scene'] must be a SceneSpec, got {type(spec).__name__}")
        self._placed = len(self._place(spec, given))
        self._scene = spec.scenario
        self._grasped = 0
        self._out = 0
        self._steps = 0
        self._no_change = 0
        self._episode_limit = self.max_steps if self.max_steps is not None else max(5 * len(spec.objects), 1)
        self._heightmap = self.world.observe()[0]
        return self._observation(), self._counts()

    def step(self, action: object) -> tuple[dict, float, bool, bool, dict]:
        self._require_open()
        if self._heightmap is None:
            raise RuntimeError("call reset() before step()")
        decoded = self.codec.decode(action)  # ValueError before anything changes
        before = self._heightmap
        position = self.target_position(decoded)
        target = self.world.object_under(position[0], position[1])
        outcome = self._execute(decoded, position)
        success, out_now = outcome.grasp_success, len(outcome.objects_out)
        self._out += out_now
        self._grasped += int(bool(success))
        self._heightmap = self.world.observe()[0]
        changed, ratio = self._change(before.height, self._heightmap.height)
        self._steps += 1
        # 'Changed' as in ChangeReward and docs/design.md §6: more than the threshold of changed pixels.
        self._no_change = 0 if (success or changed > self.change_threshold) else self._no_change + 1
        info = {
            "primitive": decoded.primitive,
            "rotation": decoded.rotation,
            "pixel": (decoded.row, decoded.col),
            "position": position,
            "executed": outcome.executed,
            "grasp_success": success,
            "grasped_shape": object_shape(outcome.grasped_object),
            "grasped_object": outcome.grasped_object,
            "target_object": target,
            "change_ratio": ratio,
            "changed_pixels": changed,
            "objects_out_step": out_now,
            **self._counts(),
        }
        terminated = info["objects_remaining"] == 0
        truncated = not terminated and (self._steps >= self._episode_limit or self._no_change >= self.max_no_change)
        # The env's own reward: 1 per successful grasp, 0 for a step that lost an object (docs/design.md §6).
        reward = float(bool(success) and out_now == 0)
        return self._observation(), reward, terminated, truncated, info

    # -- saved states: searches over actions (experiments.oracles) --------------------------------
    def save_state(self) -> EnvState:
        """The episode as it is now (physics, counters, observation). :meth:`restore_state` puts the
        env back while no object has left the table since: a grasp that held, or an object out of
        the workspace, removes a body, which PyBullet cannot restore (replay the episode then).
        :meth:`discard_state` frees the memory."""
        self._require_open()
        if self._heightmap is None:
            raise RuntimeError("call reset() before save_state()")
        counters = (self._placed, self._grasped, self._out, self._steps, self._no_change, self._episode_limit)
        return EnvState(self.world.save_state(), counters, self._heightmap)

    def restore_state(self, state: EnvState) -> tuple[dict, dict]:
        """Back to ``state``: the observation and counts then. ``ValueError`` where objects have
        left the table since, or a reset came between."""
        self._require_open()
        self.world.restore_state(state.world)
        self._placed, self._grasped, self._out, self._steps, self._no_change, self._episode_limit = state.counters
        self._heightmap = state.heightmap
        return self._observation(), self._counts()

    def discard_state(self, state: EnvState) -> None:
        """Free ``state``'s saved physics (one already freed is ignored)."""
        self.world.discard_state(state.world)

    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: an oblique RGB view ``(360, 480, 3)`` uint8 of the table and the arm, seen
        from the workspace's -y side (+x to the right, the robot on the left)."""
        self._require_open()
        if self.render_mode != "rgb_array":
            return None
        cx, cy, _ = self.world.bounds.center
        # From the -y side: +x to the right and the robot on the left, as in the top-down pictures.
        view = CameraConfig(position=(cx - 0.12, cy - 0.62, 0.55), target=(cx - 0.12, cy + 0.02, 0.04), fov_deg=55.0,
                            image_size=RENDER_SIZE, name="render")
        return self.world.snapshot(view)

    def close(self) -> None:
        """Disconnect the simulator; safe to call twice. ``reset``, ``step`` and ``render`` then raise."""
        self.world.close()
        self._closed = True

    def _require_open(self) -> None:
        if self._closed:
            raise RuntimeError("this PushGraspEnv is closed: make a new one (close() disconnected its simulator)")

    @staticmethod
    def _sim_mode(render_mode: str | None) -> str:
        """PyBullet's GUI for ``"human"`` where a display can be had; else headless, with a warning."""
        if render_mode != "human":
            return "direct"
        problem = display_problem()
        if problem is None:
            return "gui"
        warnings.warn(f"render_mode='human' needs a display ({problem}): the env runs headless and shows nothing; "
                      "use render_mode='rgb_array' for frames", UserWarning, stacklevel=3)
        return "direct"

    # -- parts of a reset and a step -----------------------------------------------------------
    def _place(self, spec: SceneSpec, given: bool) -> list[str]:
        """Build ``spec``; names of the objects placed. A scene file or a given spec that loses
        objects warns, naming each and why; one that places none is a ``ValueError``."""
        build = self.world.place_scene(spec)
        from_file = any(o.line is not None for o in spec.objects)
        source = f"scene file {spec.scenario!r}" if from_file else f"scene {spec.scenario!r}"
        if spec.objects and not build.kept:
            raise ValueError(f"{build.summary(source)}; none could be placed")
        if build.dropped and (from_file or given):
            warnings.warn(build.summary(source), UserWarning, stacklevel=3)
        return build.kept


    def target_position(self, action: DecodedAction) -> tuple[float, float, float]:
        """World target (metres) of a decoded action: pixel centre, z from the height map (docs/design.md §3)."""
        assert self._heightmap is not None
        x, y = self.world.grid.pixel_to_world(action.row, action.col)
        surface = float(self._heightmap.height[action.row, action.col])
        if action.primitive == "grasp":
            z = max(surface - GRASP_DEPTH, MIN_GRASP_Z)
        else:
            z = surface + PUSH_CLEARANCE
        z = min(z, self.world.bounds.z[1] - 0.05)
        return float(x), float(y), self.world.bounds.z[0] + z

    def _execute(self, action: DecodedAction, position: tuple[float, float, float]) -> ActionOutcome:
        """Run the primitive on the table; it settles and removes what left the workspace."""
        return self.world.execute(action.primitive, *position, self.codec.angle(action.rotation), self.push_distance)

    @staticmethod
    def _change(before: np.ndarray, after: np.ndarray) -> tuple[int, float]:
        """Changed pixels (height moved > 1 cm) and tau = changed / occupied before, in [0, 1]."""
        changed = changed_pixels(before, after)
        occupied = int(np.count_nonzero(before > OCCUPIED_HEIGHT))
        ratio = 0.0 if occupied == 0 else min(1.0, changed / occupied)
        return changed, ratio

    def _counts(self) -> dict[str, int]:
        return {
            "num_objects": self._placed,
            "objects_remaining": len(self.world.object_names),
            "objects_grasped": self._grasped,
            "objects_out": self._out,
            "scene": self._scene,
        }

    def _observation(self) -> dict[str, np.ndarray]:
        assert self._heightmap is not None
        height_dtype = self._height_dtype
        return {
            "color": np.ascontiguousarray(self._heightmap.color.transpose(2, 0, 1)),
            "height": self._heightmap.height[None].astype(height_dtype),
        }

    @property
    def episode_start_state(self) -> dict[str, Any] | None:
        """``np_random``'s bit-generator state when this episode's scene was drawn: restore it and
        ``reset()`` without a seed to draw the same scene again (a faithful resume replays the
        episode's actions from there). None before the first reset."""
        return copy.deepcopy(self._episode_start_state)

    @property
    def heightmap_resolution(self) -> float:
        """Metres per height-map pixel (the workspace's width / S)."""
        return self.world.grid.resolution

    @property
    def heightmap(self) -> Heightmap | None:
        """The latest fused heightmap (HWC colour, metres), or None before ``reset``."""
        return self._heightmap

    def __repr__(self) -> str:
        size = self.codec.height
        return (f"PushGraspEnv({size}x{size}, R={self.codec.num_rotations}, primitives={self.codec.primitives}, "
                f"{len(self.world.cameras)} camera(s), scenario={self.scenario!r})")
