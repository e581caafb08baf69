"""RGB-D cameras: configuration, the dual / single / top rigs, and capture in PyBullet."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, Heightmap, HeightmapGrid, WorkspaceBounds, views_to_heightmap

if TYPE_CHECKING:
    from sb3_pushgrasp.sim.simulator import Simulator

__all__ = ["RIG_NAMES", "CameraConfig", "CameraImage", "capture", "capture_heightmap", "make_rig"]

RIG_NAMES = ("dual", "single", "top")


def _vector(name: str, value: Sequence[float]) -> tuple[float, float, float]:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"camera {name} must be 3 finite numbers, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole RGB-D camera.

    :param position: camera centre in world metres.
    :param target: world point on the optical axis.
    :param up: world direction that appears up in the image (not parallel to the view).
    :param fov_deg: vertical field of view, degrees in (0, 180).
    :param image_size: ``(width, height)`` in pixels.
    :param near: near clipping distance, metres (> 0).
    :param far: far clipping distance, metres (> near).
    :param depth_noise: standard deviation of Gaussian depth noise, metres (0 = exact).
    :param name: label used in pictures and logs.
    """

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov_deg: float = 45.0
    image_size: tuple[int, int] = (640, 480)
    near: float = 0.05
    far: float = 2.0
    depth_noise: float = 0.0
    name: str = field(default="camera", compare=False)

    def __post_init__(self) -> None:
        position, target, up = _vector("position", self.position), _vector("target", self.target), _vector("up", self.up)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "up", up)
        forward = np.subtract(target, position)
        if np.linalg.norm(forward) < 1e-9:
            raise ValueError(f"camera position and target must differ, both are {position}")
        if np.linalg.norm(np.cross(forward, up)) < 1e-9 * np.linalg.norm(forward) * max(np.linalg.norm(up), 1e-12):
            raise ValueError(f"camera up {up} must not be zero or parallel to the view direction {tuple(forward)}")
        if not (isinstance(self.fov_deg, (int, float)) and 0.0 < self.fov_deg < 180.0):
            raise ValueError(f"camera fov_deg must be in (0, 180) degrees, got {self.fov_deg!r}")
        size = tuple(self.image_size)
        if len(size) != 2 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0 for v in size):
            raise ValueError(f"camera image_size must be (width, height) positive integers, got {self.image_size!r}")
        object.__setattr__(self, "image_size", (int(size[0]), int(size[1])))
        if not (math.isfinite(self.near) and math.isfinite(self.far) and 0.0 < self.near < self.far):
            raise ValueError(f"camera clipping needs 0 < near < far, got near={self.near!r}, far={self.far!r}")
        if not (math.isfinite(self.depth_noise) and self.depth_noise >= 0.0):
            raise ValueError(f"camera depth_noise must be a finite standard deviation >= 0 m, got {self.depth_noise!r}")

    @property
    def width(self) -> int:
        return self.image_size[0]

    @property
    def height(self) -> int:
        return self.image_size[1]

    def intrinsics(self) -> np.ndarray:
        """``(3, 3)`` pinhole matrix in pixels (square pixels, principal point at the centre)."""
        focal = (self.height / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        return np.array([[focal, 0.0, self.width / 2.0], [0.0, focal, self.height / 2.0], [0.0, 0.0, 1.0]])

    def pose(self) -> np.ndarray:
        """``(4, 4)`` camera-to-world transform, camera axes as OpenCV (x right, y down, z forward)."""
        forward = np.subtract(self.target, self.position)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        pose = np.eye(4)
        pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, self.position
        return pose

    def with_image_size(self, image_size: tuple[int, int]) -> CameraConfig:
        """A copy with another ``(width, height)``; intrinsics scale with it."""
        return replace(self, image_size=image_size)


@dataclass
class CameraImage:
    """One capture: ``rgb`` ``(H, W, 3)`` uint8 and ``depth`` ``(H, W)`` float32 metres (z-depth)."""

    rgb: np.ndarray
    depth: np.ndarray
    camera: CameraConfig


def _oblique_camera(bounds: WorkspaceBounds, side: float, image_size: tuple[int, int], name: str) -> CameraConfig:
    """A camera outside the workspace on the +y (side=1) or -y (side=-1) edge, tilted down at it."""
    cx, cy, _ = bounds.center
    half = (bounds.y[1] - bounds.y[0]) / 2.0
    return CameraConfig(
        position=(cx, cy + side * (half + 0.38), 0.52),
        target=(cx, cy, 0.0),
        fov_deg=52.0,
        image_size=image_size,
        near=0.1,
        far=2.0,
        name=name,
    )


def make_rig(
    name: str,
    bounds: WorkspaceBounds = DEFAULT_BOUNDS,
    image_size: tuple[int, int] = (640, 480),
) -> list[CameraConfig]:
    """The named camera rig over ``bounds``.

    :param name: ``"dual"`` (two oblique cameras on opposite sides), ``"single"`` (one of them),
        ``"top"`` (one camera straight above the workspace centre; ground truth in tests).
    :param image_size: ``(width, height)`` of every camera.
    """
    if name not in RIG_NAMES:
        raise ValueError(f"unknown camera rig {name!r}; allowed: {', '.join(RIG_NAMES)}")
    left = _oblique_camera(bounds, 1.0, image_size, "left")
    right = _oblique_camera(bounds, -1.0, image_size, "right")
    if name == "dual":
        return [left, right]
    if name == "single":
        return [left]
    cx, cy, _ = bounds.center
    half_diagonal = math.hypot(bounds.x[1] - bounds.x[0], bounds.y[1] - bounds.y[0]) / 2.0
    height = 1.2
    fov = 2.0 * math.degrees(math.atan((half_diagonal + 0.01) / (height - bounds.z[1] / 2)))
    return [CameraConfig(position=(cx, cy, height), target=(cx, cy, 0.0), up=(1.0, 0.0, 0.0), fov_deg=fov,
                         image_size=image_size, near=0.1, far=2.0, name="top")]


def _projection_matrix(client: object, camera: CameraConfig) -> list[float]:
    return client.computeProjectionMatrixFOV(  # type: ignore[attr-defined]
        fov=camera.fov_deg, aspect=camera.width / camera.height, nearVal=camera.near, farVal=camera.far
    )


def capture(sim: Simulator, camera: CameraConfig, rng: np.random.Generator | None = None) -> CameraImage:
    """Render ``camera`` in ``sim`` with PyBullet's TinyRenderer.

    :param rng: source of depth noise; required when ``camera.depth_noise > 0``.
    :return: RGB uint8 ``(H, W, 3)`` and metric z-depth float32 ``(H, W)``.
    """
    client = sim.client
    view = client.computeViewMatrix(camera.position, camera.target, camera.up)
    _, _, rgba, depth_buffer, _ = client.getCameraImage(
        camera.width,
        camera.height,
        viewMatrix=view,
        projectionMatrix=_projection_matrix(client, camera),
        shadow=0,
        renderer=client.ER_TINY_RENDERER,
        flags=client.ER_NO_SEGMENTATION_MASK,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[..., :3].copy()
    buffer = np.asarray(depth_buffer, dtype=np.float32).reshape(camera.height, camera.width)
    near, far = camera.near, camera.far
    depth = (far * near / (far - (far - near) * buffer)).astype(np.float32)
    if camera.depth_noise > 0:
        if rng is None:
            raise ValueError("a camera with depth_noise > 0 needs an rng (numpy.random.Generator)")
        depth += rng.normal(0.0, camera.depth_noise, size=depth.shape).astype(np.float32)
    return CameraImage(rgb=rgb, depth=depth, camera=camera)


def capture_heightmap(
    sim: Simulator,
    cameras: Sequence[CameraConfig],
    grid: HeightmapGrid,
    rng: np.random.Generator | None = None,
) -> tuple[Heightmap, list[CameraImage]]:
    """Capture every camera and fuse the views into one heightmap over ``grid``."""
    images = [capture(sim, camera, rng) for camera in cameras]
    views = [(image.rgb, image.depth, image.camera.intrinsics(), image.camera.pose()) for image in images]
    return views_to_heightmap(views, grid), images
