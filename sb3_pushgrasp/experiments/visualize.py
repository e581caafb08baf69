"""``sb3-pushgrasp visualize``: one scene, its heightmaps, the push and grasp Q maps and the chosen action."""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from sb3_pushgrasp.experiments.pictures import colorize, panel

__all__ = ["q_map_picture", "visualize"]


def _draw_action(image: np.ndarray, row: int, col: int, angle: float, size: int) -> np.ndarray:
    """Mark the chosen pixel and draw its direction (column = +x, row = +y) on an upscaled copy."""
    image = image.copy()
    scale = image.shape[0] / size
    centre = (int((col + 0.5) * scale), int((row + 0.5) * scale))
    tip = (int(centre[0] + 0.08 * image.shape[0] * math.cos(angle)), int(centre[1] + 0.08 * image.shape[0] * math.sin(angle)))
    cv2.circle(image, centre, max(3, image.shape[0] // 60), (255, 0, 0), 2)
    cv2.arrowedLine(image, centre, tip, (255, 0, 0), 2, tipLength=0.3)
    return image


def q_map_picture(color: np.ndarray, height: np.ndarray, q_maps: np.ndarray, primitives: tuple[str, ...],
                  action: tuple[int, int, int, int], num_rotations: int, panel_height: int = 320) -> np.ndarray:
    """RGB picture: colour heightmap, height map, then per primitive its Q map (max over rotations).

    :param color: ``(S, S, 3)`` uint8; ``height`` ``(S, S)`` metres; ``q_maps`` ``(P, R, S, S)``.
    :param action: chosen ``(primitive index, rotation, row, col)``, drawn on every panel.
    """
    size = height.shape[0]
    p, r, row, col = action
    angle = 2 * math.pi * r / num_rotations
    low, high = float(q_maps.min()), float(q_maps.max())
    images = [(color, "colour heightmap"), (colorize(height, 0.0, max(0.1, float(height.max()))), "height map")]
    for index, name in enumerate(primitives):
        label = f"{name} Q (max over rotations) {low:.2f}..{high:.2f}"
        images.append((colorize(q_maps[index].max(axis=0), low, high), label))
    chosen = f"chosen: {primitives[p]} at ({row}, {col}), {math.degrees(angle):.1f} deg"
    panels = []
    for k, (image, label) in enumerate(images):
        big = cv2.resize(image, (panel_height, panel_height), interpolation=cv2.INTER_NEAREST)
        panels.append(panel(_draw_action(big, row, col, angle, size), chosen if k == 0 else label, panel_height))
    return np.concatenate(panels, axis=1)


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
                                base.codec.num_rotations)
    finally:
        env.close()
    if not cv2.imwrite(output, picture[..., ::-1]):
        raise ValueError(f"cannot write {output!r}")
    return {"output": output, "primitive": base.codec.primitives[p], "rotation": r, "pixel": (row, col),
            "q_value": float(maps[p, r, row, col])}
