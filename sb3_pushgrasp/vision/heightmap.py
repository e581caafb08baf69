"""Depth images to top-down heightmaps, multi-view fusion, pixel <-> world (pure NumPy).

Conventions (docs/design.md §3-§4):

- World frame in metres, z up, table top at ``z = bounds.z[0]``.
- Heightmap pixel ``(row i, col j)`` covers world x in ``[x_min + j*res, x_min + (j+1)*res)``
  and world y in ``[y_min + i*res, y_min + (i+1)*res)``.
- Camera frame is OpenCV's: x right, y down, z forward (along the optical axis).
- Heights are metres above the table; pixels that no point fell into are 0 (height) and
  black (colour).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_BOUNDS",
    "OCCUPIED_HEIGHT",
    "Heightmap",
    "HeightmapGrid",
    "WorkspaceBounds",
    "depth_to_camera_points",
    "fill_gaps",
    "fuse_heightmaps",
    "points_to_heightmap",
    "transform_points",
    "views_to_heightmap",
]

OCCUPIED_HEIGHT = 0.01  # metres: a heightmap pixel higher than this holds an object (the one threshold)


def _check_interval(name: str, interval: tuple[float, float]) -> tuple[float, float]:
    low, high = (float(v) for v in interval)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ValueError(f"{name} bounds must be finite with min < max, got {interval!r}")
    return low, high


@dataclass(frozen=True)
class WorkspaceBounds:
    """Axis-aligned workspace box in world metres: ``x``, ``y``, ``z`` as ``(min, max)``."""

    x: tuple[float, float] = (0.276, 0.724)
    y: tuple[float, float] = (-0.224, 0.224)
    z: tuple[float, float] = (0.0, 0.3)

    def __post_init__(self) -> None:
        for name in ("x", "y", "z"):
            object.__setattr__(self, name, _check_interval(name, getattr(self, name)))

    @property
    def center(self) -> tuple[float, float, float]:
        """Centre of the box, metres."""
        return tuple((low + high) / 2 for low, high in (self.x, self.y, self.z))  # type: ignore[return-value]

    def contains(self, x: float, y: float, z: float | None = None) -> bool:
        """Whether a world point lies inside the box (z ignored when ``None``)."""
        inside_xy = self.x[0] <= x <= self.x[1] and self.y[0] <= y <= self.y[1]
        return inside_xy and (z is None or self.z[0] <= z <= self.z[1])

    def as_array(self) -> np.ndarray:
        """``(3, 2)`` float array ``[[x_min, x_max], [y_min, y_max], [z_min, z_max]]``."""
        return np.array([self.x, self.y, self.z], dtype=np.float64)


DEFAULT_BOUNDS = WorkspaceBounds()


@dataclass(frozen=True)
class HeightmapGrid:
    """A square heightmap of ``size`` x ``size`` pixels over the xy extent of ``bounds``."""

    bounds: WorkspaceBounds = DEFAULT_BOUNDS
    size: int = 224

    def __post_init__(self) -> None:
        if isinstance(self.size, bool) or not isinstance(self.size, (int, np.integer)) or self.size < 1:
            raise ValueError(f"heightmap size must be a positive integer, got {self.size!r}")
        width = self.bounds.x[1] - self.bounds.x[0]
        depth = self.bounds.y[1] - self.bounds.y[0]
        if not math.isclose(width, depth, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"heightmap needs a square workspace, got x extent {width} m and y extent {depth} m")

    @property
    def resolution(self) -> float:
        """Metres per pixel."""
        return (self.bounds.x[1] - self.bounds.x[0]) / self.size

    def pixel_to_world(self, row: np.ndarray | float, col: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """World ``(x, y)`` of pixel centres; ``row`` and ``col`` may be arrays (any shape)."""
        x = self.bounds.x[0] + (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution
        y = self.bounds.y[0] + (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution
        return x, y

    def world_to_pixel(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """``(row, col)`` integer pixel indices covering world ``(x, y)``; may lie off the grid."""
        col = np.floor((np.asarray(x, dtype=np.float64) - self.bounds.x[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y, dtype=np.float64) - self.bounds.y[0]) / self.resolution).astype(np.int64)
        return row, col

    def contains_pixel(self, row: int, col: int) -> bool:
        """Whether ``(row, col)`` is a pixel of this grid."""
        return 0 <= row < self.size and 0 <= col < self.size


@dataclass
class Heightmap:
    """A top-down view of the workspace.

    ``color`` ``(S, S, 3)`` uint8, ``height`` ``(S, S)`` float32 metres above the table, ``seen``
    ``(S, S)`` bool: pixels that received at least one point (the others are 0 and black).
    """

    color: np.ndarray
    height: np.ndarray
    seen: np.ndarray


def depth_to_camera_points(depth: np.ndarray, intrinsics: np.ndarray) -> np.ndarray:
    """Back-project a metric depth image to camera-frame points.

    :param depth: ``(H, W)`` z-depth along the optical axis, metres.
    :param intrinsics: ``(3, 3)`` pinhole matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` with the
        pixel ``(u, v)`` centre at ``(u + 0.5, v + 0.5)``.
    :return: ``(H, W, 3)`` float32 points in the OpenCV camera frame.
    """
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise ValueError(f"depth must be a (H, W) array, got shape {depth.shape}")
    height, width = depth.shape
    fx, fy = intrinsics[0, 0], intrinsics[1, 1]
    cx, cy = intrinsics[0, 2], intrinsics[1, 2]
    u = (np.arange(width, dtype=np.float32) + 0.5 - cx) / fx
    v = (np.arange(height, dtype=np.float32) + 0.5 - cy) / fy
    points = np.empty((height, width, 3), dtype=np.float32)
    points[..., 0] = u[None, :] * depth
    points[..., 1] = v[:, None] * depth
    points[..., 2] = depth
    return points


def transform_points(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Apply a ``(4, 4)`` rigid transform to ``(..., 3)`` points; returns the same shape."""
    rotation, translation = pose[:3, :3].astype(np.float32), pose[:3, 3].astype(np.float32)
    return points @ rotation.T + translation


def points_to_heightmap(
    points: np.ndarray,
    colors: np.ndarray,
    grid: HeightmapGrid,
    z_tolerance: float = 0.005,
) -> Heightmap:
    """Rasterise world points into a heightmap, keeping the highest point per pixel.

    :param points: ``(N, 3)`` (or ``(H, W, 3)``) world points, metres.
    :param colors: ``(N, 3)`` (or ``(H, W, 3)``) uint8 colours of the points.
    :param grid: the heightmap grid; points outside its xy extent or above ``z_max`` are dropped.
    :param z_tolerance: points down to this far below the table are kept (depth noise) and
        clipped to height 0, so that the table keeps its colour.
    :return: the heightmap, heights in metres above ``bounds.z[0]``.
    """
    points = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    colors = np.asarray(colors, dtype=np.uint8).reshape(-1, 3)
    if len(points) != len(colors):
        raise ValueError(f"points and colors differ in count: {len(points)} vs {len(colors)}")
    bounds = grid.bounds
    z = points[:, 2] - bounds.z[0]
    rows, cols = grid.world_to_pixel(points[:, 0], points[:, 1])
    keep = (
        (rows >= 0) & (rows < grid.size) & (cols >= 0) & (cols < grid.size)
        & (z >= -z_tolerance) & (z <= bounds.z[1] - bounds.z[0]) & np.isfinite(z)
    )
    flat = rows[keep] * grid.size + cols[keep]
    heights = np.clip(z[keep], 0.0, None)
    kept_colors = colors[keep]
    height_map = np.zeros(grid.size * grid.size, dtype=np.float32)
    np.maximum.at(height_map, flat, heights)
    # Each pixel takes the colour of its highest point; of equal highest points, the last one.
    highest = np.flatnonzero(heights == height_map[flat])
    winner = np.full(grid.size * grid.size, -1, dtype=np.int64)
    np.maximum.at(winner, flat[highest], highest)
    seen = winner >= 0
    color_map = np.zeros((grid.size * grid.size, 3), dtype=np.uint8)
    color_map[seen] = kept_colors[winner[seen]]
    shape = (grid.size, grid.size)
    return Heightmap(color=color_map.reshape(*shape, 3), height=height_map.reshape(shape), seen=seen.reshape(shape))


def fill_gaps(heightmap: Heightmap, passes: int = 1) -> Heightmap:
    """Fill one-pixel sampling gaps of a single view.

    A camera pixel seen at a grazing angle covers more than one heightmap cell but its point lands
    in only one, which leaves thin unseen lines. An unseen pixel whose two opposite neighbours
    (up-down, left-right or a diagonal) are both seen takes the lower of that pair (the highest
    such value over the four pairs), so objects do not grow into their shadows; occlusion shadows,
    seen from one side only, stay unseen.

    :param heightmap: one view's heightmap, ``(S, S)``.
    :param passes: how many passes to run (each closes gaps one pixel wide).
    """
    color, height, seen = heightmap.color.copy(), heightmap.height.copy(), heightmap.seen.copy()
    pairs = (((0, 1), (2, 1)), ((1, 0), (1, 2)), ((0, 0), (2, 2)), ((0, 2), (2, 0)))
    for _ in range(passes):
        score = np.pad(np.where(seen, height, np.nan), 1, constant_values=np.nan)
        padded_color = np.pad(color, ((1, 1), (1, 1), (0, 0)))
        rows, cols = np.nonzero(~seen)  # only unseen pixels can be filled
        best = np.full(len(rows), -np.inf, dtype=np.float32)
        best_color = np.zeros((len(rows), 3), dtype=np.uint8)
        for (ra, ca), (rb, cb) in pairs:
            a, b = score[rows + ra, cols + ca], score[rows + rb, cols + cb]
            better = ~np.isnan(a) & ~np.isnan(b) & (np.fmin(a, b) > best)
            best[better] = np.fmin(a, b)[better]
            from_a = (a <= b)[better]
            best_color[better] = np.where(from_a[:, None], padded_color[rows[better] + ra, cols[better] + ca],
                                          padded_color[rows[better] + rb, cols[better] + cb])
        fill = np.isfinite(best)
        height[rows[fill], cols[fill]] = best[fill]
        color[rows[fill], cols[fill]] = best_color[fill]
        seen[rows[fill], cols[fill]] = True
    return Heightmap(color=color, height=height, seen=seen)


def fuse_heightmaps(heightmaps: Sequence[Heightmap]) -> Heightmap:
    """Fuse views of one grid: per pixel the highest seen point wins, with its colour.

    :param heightmaps: heightmaps of equal shape ``(S, S)``.
    """
    if not heightmaps:
        raise ValueError("fuse_heightmaps needs at least one heightmap")
    heights = np.stack([h.height for h in heightmaps])  # (V, S, S)
    # Unseen pixels must never win over a seen table pixel (both are height 0).
    score = np.where(np.stack([h.seen for h in heightmaps]), heights, -np.inf)
    best = np.argmax(score, axis=0)  # (S, S)
    colors = np.stack([h.color for h in heightmaps])  # (V, S, S, 3)
    rows, cols = np.indices(best.shape)
    seen = np.any(np.stack([h.seen for h in heightmaps]), axis=0)
    return Heightmap(color=colors[best, rows, cols], height=heights[best, rows, cols], seen=seen)


def views_to_heightmap(
    views: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    grid: HeightmapGrid,
    gap_passes: int = 1,
) -> Heightmap:
    """Fuse camera views into one heightmap: per view rasterise and :func:`fill_gaps`, then fuse.

    :param views: per camera ``(rgb (H, W, 3) uint8, depth (H, W) metres, intrinsics (3, 3),
        camera-to-world pose (4, 4))``.
    :param grid: the heightmap grid.
    :param gap_passes: gap-filling passes per view (0 = none).
    """
    maps = []
    for rgb, depth, intrinsics, pose in views:
        world = transform_points(depth_to_camera_points(depth, intrinsics), pose)
        maps.append(fill_gaps(points_to_heightmap(world, rgb, grid), gap_passes))
    return fuse_heightmaps(maps)
