"""Heightmap maths without PyBullet."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_pushgrasp.vision.heightmap import (
    Heightmap,
    HeightmapGrid,
    WorkspaceBounds,
    depth_to_camera_points,
    fill_gaps,
    fuse_heightmaps,
    points_to_heightmap,
    transform_points,
)

BOUNDS = WorkspaceBounds(x=(0.0, 0.32), y=(-0.16, 0.16), z=(0.0, 0.3))


def top_down_camera(height: float, focal: float, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Intrinsics and pose of a camera at (0.16, 0, height) looking straight down, image x along world x."""
    intrinsics = np.array([[focal, 0, size / 2], [0, focal, size / 2], [0, 0, 1]])
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]])  # columns: right, down, forward
    pose[:3, 3] = (0.16, 0.0, height)
    return intrinsics, pose


def render_box_depth(size: int, focal: float, height: float, box: tuple[float, float, float, float, float]) -> np.ndarray:
    """Exact depth of a flat table plus an axis-aligned box (x0, x1, y0, y1, top) for the camera above."""
    intrinsics, pose = top_down_camera(height, focal, size)
    depth = np.full((size, size), height, dtype=np.float32)
    for _ in range(3):  # fixed point: a ray's (x, y) at the box top differs from the table's
        world = transform_points(depth_to_camera_points(depth, intrinsics), pose)
        x0, x1, y0, y1, top = box
        on_box = (world[..., 0] >= x0) & (world[..., 0] < x1) & (world[..., 1] >= y0) & (world[..., 1] < y1)
        depth = np.where(on_box, height - top, height).astype(np.float32)
    return depth


@pytest.mark.parametrize("size", [32, 64, 112, 224])
def test_pixel_world_round_trip(size):
    grid = HeightmapGrid(BOUNDS, size)
    rows, cols = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    x, y = grid.pixel_to_world(rows, cols)
    back_rows, back_cols = grid.world_to_pixel(x, y)
    np.testing.assert_array_equal(back_rows, rows)
    np.testing.assert_array_equal(back_cols, cols)
    # Pixel (i, j) covers x in [x_min + j res, x_min + (j+1) res), y likewise with i.
    assert grid.world_to_pixel(BOUNDS.x[0] + 1e-9, BOUNDS.y[0] + 1e-9) == (0, 0)
    assert grid.world_to_pixel(BOUNDS.x[0] + 2.5 * grid.resolution, BOUNDS.y[0] + 0.5 * grid.resolution) == (0, 2)


def test_flat_plane_gives_height_zero():
    size, focal, height = 240, 400.0, 0.6  # covers +-0.18 m
    intrinsics, pose = top_down_camera(height, focal, size)
    depth = np.full((size, size), height, dtype=np.float32)
    colors = np.full((size, size, 3), 90, dtype=np.uint8)
    grid = HeightmapGrid(BOUNDS, 32)
    heightmap = points_to_heightmap(transform_points(depth_to_camera_points(depth, intrinsics), pose), colors, grid)
    assert heightmap.seen.all()
    np.testing.assert_allclose(heightmap.height, 0.0, atol=1e-6)
    assert (heightmap.color == 90).all()


def test_box_gives_footprint_and_height():
    size, focal, height = 400, 800.0, 0.6
    box = (0.10, 0.18, -0.04, 0.02, 0.05)  # x0, x1, y0, y1 (metres), top 5 cm
    depth = render_box_depth(size, focal, height, box)
    intrinsics, pose = top_down_camera(height, focal, size)
    grid = HeightmapGrid(BOUNDS, 32)  # 1 cm per pixel
    heightmap = points_to_heightmap(transform_points(depth_to_camera_points(depth, intrinsics), pose),
                                    np.zeros((size, size, 3), np.uint8), grid)
    occupied = heightmap.height > 0.01
    rows, cols = np.nonzero(occupied)
    # Footprint: x 0.10-0.18 -> cols 10..17, y -0.04-0.02 -> rows 12..17.
    assert (cols.min(), cols.max(), rows.min(), rows.max()) == (10, 17, 12, 17)
    np.testing.assert_allclose(heightmap.height[occupied], 0.05, atol=1e-4)
    assert occupied.sum() == 8 * 6


def test_highest_point_wins_and_points_outside_are_dropped():
    grid = HeightmapGrid(BOUNDS, 32)
    points = np.array([[0.005, -0.155, 0.02], [0.005, -0.155, 0.07], [0.005, -0.155, 0.01],
                       [0.5, 0.0, 0.05], [0.1, 0.0, 0.5], [0.1, 0.0, -0.05]])
    colors = np.array([[1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4], [5, 5, 5], [6, 6, 6]], dtype=np.uint8)
    heightmap = points_to_heightmap(points, colors, grid)
    assert heightmap.height[0, 0] == pytest.approx(0.07)
    assert tuple(heightmap.color[0, 0]) == (2, 2, 2)
    assert heightmap.seen.sum() == 1  # outside xy, above z_max, below the table: dropped


def test_fusion_takes_highest_and_fills_what_one_view_missed():
    shape = (4, 4)
    first = Heightmap(np.zeros((*shape, 3), np.uint8), np.zeros(shape, np.float32), np.zeros(shape, bool))
    second = Heightmap(np.zeros((*shape, 3), np.uint8), np.zeros(shape, np.float32), np.zeros(shape, bool))
    first.seen[0, :] = True
    first.height[0, 1] = 0.03
    first.color[0, 1] = 10
    second.seen[:, 0] = True
    second.height[0, 0] = 0.05
    second.color[0, 0] = 20
    fused = fuse_heightmaps([first, second])
    assert fused.height[0, 0] == pytest.approx(0.05) and fused.color[0, 0, 0] == 20
    assert fused.height[0, 1] == pytest.approx(0.03) and fused.color[0, 1, 0] == 10
    assert fused.seen.sum() == 7  # the union of both views
    assert fused.height[~fused.seen].max() == 0


def test_fill_gaps_closes_thin_lines_but_not_shadows():
    shape = (10, 10)
    seen = np.ones(shape, bool)
    seen[4, :] = False  # a one-pixel sampling line
    seen[:, 7:] = False  # a wide shadow
    heightmap = Heightmap(np.full((*shape, 3), 50, np.uint8), np.full(shape, 0.02, np.float32), seen)
    filled = fill_gaps(heightmap)
    assert filled.seen[4, :7].all() and filled.height[4, 3] == pytest.approx(0.02)
    assert not filled.seen[:, 8:].any()


@pytest.mark.parametrize("bad", [dict(x=(0.5, 0.1)), dict(y=(0.0, float("nan"))), dict(z=(0.3, 0.3))])
def test_bad_bounds_name_the_value(bad):
    with pytest.raises(ValueError, match="bounds must be finite"):
        WorkspaceBounds(**bad)


def test_bad_grid_size():
    with pytest.raises(ValueError, match="positive integer"):
        HeightmapGrid(BOUNDS, 0)
    with pytest.raises(ValueError, match="square workspace"):
        HeightmapGrid(WorkspaceBounds(x=(0, 0.4), y=(0, 0.3)), 32)


# -- the sparse rasteriser and gap filler against the dense forms they replaced ------------------
def _dense_points_to_heightmap(points: np.ndarray, colors: np.ndarray, grid: HeightmapGrid) -> Heightmap:
    """Sort by pixel, then height: the last entry of each pixel's run is its highest point."""
    z = points[:, 2] - grid.bounds.z[0]
    rows, cols = grid.world_to_pixel(points[:, 0], points[:, 1])
    keep = (rows >= 0) & (rows < grid.size) & (cols >= 0) & (cols < grid.size) & (z >= -0.005) & (z <= 0.3)
    flat, heights, kept = rows[keep] * grid.size + cols[keep], np.clip(z[keep], 0.0, None), colors[keep]
    order = np.lexsort((heights, flat))
    flat, heights, kept = flat[order], heights[order], kept[order]
    last = np.ones(len(flat), dtype=bool)
    last[:-1] = flat[1:] != flat[:-1]
    pixels = grid.size ** 2
    height, color, seen = np.zeros(pixels, np.float32), np.zeros((pixels, 3), np.uint8), np.zeros(pixels, bool)
    height[flat[last]], color[flat[last]], seen[flat] = heights[last], kept[last], True
    shape = (grid.size, grid.size)
    return Heightmap(color.reshape(*shape, 3), height.reshape(shape), seen.reshape(shape))


def _dense_fill_gaps(heightmap: Heightmap) -> Heightmap:
    color, height, seen = heightmap.color.copy(), heightmap.height.copy(), heightmap.seen.copy()
    rows, cols = height.shape
    score = np.pad(np.where(seen, height, np.nan), 1, constant_values=np.nan)
    padded_color = np.pad(color, ((1, 1), (1, 1), (0, 0)))
    best, best_color = np.full(height.shape, -np.inf, dtype=np.float32), np.zeros_like(color)
    for (ra, ca), (rb, cb) in (((0, 1), (2, 1)), ((1, 0), (1, 2)), ((0, 0), (2, 2)), ((0, 2), (2, 0))):
        a, b = score[ra:ra + rows, ca:ca + cols], score[rb:rb + rows, cb:cb + cols]
        better = ~np.isnan(a) & ~np.isnan(b) & (np.fmin(a, b) > best)
        best = np.where(better, np.fmin(a, b), best)
        color_a, color_b = padded_color[ra:ra + rows, ca:ca + cols], padded_color[rb:rb + rows, cb:cb + cols]
        pair_color = np.where((a <= b)[..., None], color_a, color_b)
        best_color[better] = pair_color[better]
    fill = ~seen & np.isfinite(best)
    height[fill], color[fill] = best[fill], best_color[fill]
    return Heightmap(color, height, seen | fill)


@pytest.mark.parametrize("seed", range(4))
def test_rasterising_and_filling_match_the_dense_forms(seed):
    """Random points with many equal heights (the tie goes to the last point) and sparse coverage
    (many gaps): the same colours, heights and seen pixels, bit for bit."""
    rng = np.random.default_rng(seed)
    grid = HeightmapGrid(BOUNDS, 32)
    count = 600 + 300 * seed
    points = np.column_stack([rng.uniform(-0.02, 0.34, count), rng.uniform(-0.18, 0.18, count),
                              rng.integers(-2, 6, count) * 0.004]).astype(np.float32)
    colors = rng.integers(0, 256, (count, 3), dtype=np.uint8)
    expected = _dense_points_to_heightmap(points, colors, grid)
    got = points_to_heightmap(points, colors, grid)
    for field in ("color", "height", "seen"):
        np.testing.assert_array_equal(getattr(got, field), getattr(expected, field))
    assert (~got.seen).sum() > 50 and (got.height > 0).sum() > 50
    filled, dense = fill_gaps(got), _dense_fill_gaps(expected)
    for field in ("color", "height", "seen"):
        np.testing.assert_array_equal(getattr(filled, field), getattr(dense, field))
    assert filled.seen.sum() > got.seen.sum()
