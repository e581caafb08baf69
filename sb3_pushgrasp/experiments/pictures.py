"""Pictures of what the robot sees: camera images, depth, fused heightmaps (OpenCV, no GUI)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from sb3_pushgrasp.sim.cameras import CameraImage
from sb3_pushgrasp.vision.heightmap import Heightmap

__all__ = ["colorize", "panel", "scene_picture"]

LABEL_HEIGHT = 22


def colorize(values: np.ndarray, low: float, high: float, mask: np.ndarray | None = None) -> np.ndarray:
    """Map a ``(H, W)`` float array to an RGB uint8 image with the viridis map; ``mask`` False -> black."""
    scaled = np.clip((values - low) / max(high - low, 1e-9), 0.0, 1.0)
    image = cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_VIRIDIS)[..., ::-1]
    if mask is not None:
        image = np.where(mask[..., None], image, 0).astype(np.uint8)
    return image


def panel(image: np.ndarray, label: str, height: int) -> np.ndarray:
    """Resize an RGB image to ``height`` rows (nearest) and put a label strip above it."""
    width = round(image.shape[1] * height / image.shape[0])
    body = cv2.resize(image, (width, height), interpolation=cv2.INTER_NEAREST)
    strip = np.full((LABEL_HEIGHT, width, 3), 255, dtype=np.uint8)
    cv2.putText(strip, label, (4, LABEL_HEIGHT - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return np.concatenate([strip, body], axis=0)


def _row(panels: Sequence[np.ndarray], width: int) -> np.ndarray:
    row = np.concatenate(list(panels), axis=1)
    if row.shape[1] < width:
        row = np.pad(row, ((0, 0), (0, width - row.shape[1]), (0, 0)), constant_values=255)
    return row


def scene_picture(images: Sequence[CameraImage], heightmap: Heightmap, panel_height: int = 240) -> np.ndarray:
    """One RGB picture: per camera its RGB and depth, then the fused colour heightmap and height map.

    :param images: the rig's captures.
    :param heightmap: their fusion.
    :return: ``(rows, cols, 3)`` uint8 RGB.
    """
    rows = []
    for image in images:
        finite = image.depth[image.depth < image.camera.far * 0.999]
        low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        rows.append([
            panel(image.rgb, f"{image.camera.name}: RGB", panel_height),
            panel(colorize(-image.depth, -high, -low), f"{image.camera.name}: depth {low:.2f}-{high:.2f} m", panel_height),
        ])
    z_max = max(0.1, float(heightmap.height.max()))
    height_label = f"height map 0-{z_max * 100:.0f} cm, black: unseen"
    rows.append([
        panel(heightmap.color, "fused colour heightmap", panel_height),
        panel(colorize(heightmap.height, 0.0, z_max, heightmap.seen), height_label, panel_height),
    ])
    width = max(sum(p.shape[1] for p in row) for row in rows)
    return np.concatenate([_row(row, width) for row in rows], axis=0)
