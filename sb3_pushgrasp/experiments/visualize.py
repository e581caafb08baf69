"""``sb3-pushgrasp visualize``: one scene, its heightmaps, the push and grasp Q maps and the chosen action."""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from sb3_pushgrasp.experiments.figures import draw_world_action, figure_to_rgb, pyplot, top_down_map
from sb3_pushgrasp.vision.heightmap import HeightmapGrid

__all__ = ["q_map_picture", "visualize"]


def q_map_picture(color: np.ndarray, height: np.ndarray, q_maps: np.ndarray, primitives: tuple[str, ...],
                  action: tuple[int, int, int, int], grid: HeightmapGrid, push_distance: float = 0.05,
                  dpi: int = 90) -> np.ndarray:
    """RGB picture: colour heightmap, height map, then per primitive its Q map (max over
    rotations), all seen from above, the chosen action drawn on each (as it is executed).

    :param color: ``(S, S, 3)`` uint8; ``height`` ``(S, S)`` metres; ``q_maps`` ``(P, R, S, S)``.
    :param action: chosen ``(primitive index, rotation, row, col)``.
    """
    plt = pyplot()
    p, r, row, col = action
    rotations = q_maps.shape[1]
    angle = 2 * math.pi * r / rotations
    x, y = (float(v) for v in grid.pixel_to_world(row, col))
    low, high = float(q_maps.min()), float(q_maps.max())
    figure, axes = plt.subplots(1, 2 + len(primitives), figsize=(4.6 * (2 + len(primitives)), 4.6), dpi=dpi)
    bounds = grid.bounds
    top_down_map(axes[0], color, bounds, "colour heightmap")
    top_down_map(axes[1], height * 100, bounds, "height map", cmap="viridis", vmin=0.0,
                 vmax=max(10.0, float(height.max()) * 100), colorbar="height above the table (cm)", figure=figure)
    for index, name in enumerate(primitives):
        top_down_map(axes[2 + index], q_maps[index].max(axis=0), bounds, f"{name} Q, max over {rotations} rotations",
                     cmap="magma", vmin=low, vmax=high, colorbar="Q value", figure=figure)
    for axis in axes:
        draw_world_action(axis, primitives[p], x, y, angle, push_distance)
    figure.suptitle(f"chosen: {primitives[p]} at pixel (row {row}, col {col}) = (x {x:.3f}, y {y:.3f}) m, "
                    f"{math.degrees(angle):.1f} deg counter-clockwise from +x, Q {float(q_maps[p, r, row, col]):.3f}",
                    fontsize=11)
    figure.tight_layout()
    return figure_to_rgb(figure)


def visualize(model_path: str, output: str, scenario: str | None = None, seed: int = 0,
              env_overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Reset one scene, run the Q-network, write the picture; returns the chosen action."""
    from sb3_pushgrasp.experiments.evaluate import env_settings, load_model
    from sb3_pushgrasp.experiments.train import make_env

    env_id, kwargs = env_settings(model_path, None, scenario, env_overrides)
    env = make_env(env_id, kwargs)
    try:
        model = load_model(model_path, env)
        obs, _ = env.reset(seed=seed)
        base: Any = env.unwrapped  # a PushGraspEnv
        maps = model.policy.q_maps(obs)
        index = int(np.argmax(maps))
        p, r, row, col = (int(v) for v in np.unravel_index(index, maps.shape))
        picture = q_map_picture(base.heightmap.color, base.heightmap.height, maps, base.codec.primitives, (p, r, row, col),
                                base.world.grid, base.push_distance)
    finally:
        env.close()
    if not cv2.imwrite(output, picture[..., ::-1]):
        raise ValueError(f"cannot write {output!r}")
    return {"output": output, "primitive": base.codec.primitives[p], "rotation": r, "pixel": (row, col),
            "q_value": float(maps[p, r, row, col])}
