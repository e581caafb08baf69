"""``sb3-pushgrasp scene``'s picture: what each camera sees and the fused top-down maps."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sb3_pushgrasp.experiments.figures import camera_panels, figure_to_rgb, pyplot, top_down_map
from sb3_pushgrasp.sim.cameras import CameraImage
from sb3_pushgrasp.vision.heightmap import Heightmap, WorkspaceBounds

__all__ = ["scene_picture"]

PANEL_INCHES = 4.2  # width of one panel (its colour bar included)


def scene_picture(images: Sequence[CameraImage], heightmap: Heightmap, bounds: WorkspaceBounds,
                  dpi: int = 90) -> np.ndarray:
    """One RGB picture: a row per camera (its RGB image and depth), then the fused colour
    heightmap and height map seen from above (x, y in metres, pixel rows and columns, the
    robot's side, colour bars in centimetres and metres).

    :return: ``(rows, cols, 3)`` uint8 RGB.
    """
    plt = pyplot()
    rows = len(images) + 1
    figure, axes = plt.subplots(rows, 2, figsize=(2 * PANEL_INCHES, 3.5 * rows), dpi=dpi, squeeze=False)
    for row, image in enumerate(images):
        camera_panels(axes[row], figure, image.rgb, image.depth, image.camera.far, image.camera.name)
    top_down_map(axes[-1][0], heightmap.color, bounds, "fused colour heightmap (top view)")
    z_max = max(0.1, float(heightmap.height.max()))
    top_down_map(axes[-1][1], heightmap.height * 100, bounds, "fused height map (top view; black: no camera saw it)",
                 cmap="viridis", vmin=0.0, vmax=z_max * 100, colorbar="height above the table (cm)", figure=figure,
                 unseen=~heightmap.seen)
    figure.tight_layout()
    return figure_to_rgb(figure)
