"""Figures a person reads: maps drawn as the table is seen from above, with axes and colour bars.

Every top-down map is drawn in world metres, +x to the right and +y up (``origin="lower"``:
heightmap row ``i`` grows with y, docs/design.md §3), with the heightmap's pixel columns and rows on the
top and right axes and the robot's side marked; an action is drawn in world coordinates, so an
angle counter-clockwise from +x looks counter-clockwise. Matplotlib (the ``plot`` extra) draws
them off-screen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_pushgrasp.experiments.topdown import FINGER_OPENING
from sb3_pushgrasp.vision.heightmap import WorkspaceBounds

__all__ = ["draw_world_action", "figure_to_rgb", "label_colour", "pyplot", "top_down_map"]

ACTION_COLOR = "#ff2020"
METHOD_COLOURS = {  # the four methods of Fig. 5 look the same in every figure
    "PushGrasp-v0": "C0", "PushGraspSingleView-v0": "C1", "GraspOnly-v0": "C2", "PushGraspSingleReward-v0": "C3",
    "PushGraspGain-v0": "C4",
}


def label_colour(label: str, assigned: dict[str, str]) -> str:
    """The colour of a curve's label: a Fig. 5 env id's own colour, else the next unused of
    matplotlib's cycle (``C4``, ``C5``, ...), remembered in ``assigned`` for the figure's next curves."""
    if label not in assigned:
        others = sum(name not in METHOD_COLOURS for name in assigned)
        assigned[label] = METHOD_COLOURS.get(label, f"C{len(METHOD_COLOURS) + others}")
    return assigned[label]


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the off-screen Agg backend; ``ValueError`` naming the extra if absent."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ValueError("pictures need matplotlib: pip install 'sb3-pushgrasp[plot]'") from None
    return plt


def figure_to_rgb(figure: Any) -> np.ndarray:
    """``(H, W, 3)`` uint8 RGB of a drawn figure (closed afterwards)."""
    figure.canvas.draw()
    rgb = np.asarray(figure.canvas.buffer_rgba())[..., :3].copy()
    pyplot().close(figure)
    return rgb


def top_down_map(axis: Any, image: np.ndarray, bounds: WorkspaceBounds, title: str, *, cmap: str | None = None,
                 vmin: float | None = None, vmax: float | None = None, colorbar: str | None = None,
                 figure: Any = None, unseen: np.ndarray | None = None) -> Any:
    """Draw a heightmap-shaped array ``(S, S)`` or ``(S, S, 3)`` as seen from above on ``axis``.

    :param colorbar: its label with units (a scalar map only).
    :param unseen: ``(S, S)`` bool, pixels no camera saw, drawn black.
    :return: the image artist.
    """
    size = image.shape[0]
    extent = (bounds.x[0], bounds.x[1], bounds.y[0], bounds.y[1])
    shown: Any = image
    if unseen is not None and image.ndim == 2:
        shown = np.ma.masked_where(unseen, image)
    colormap = None
    if cmap is not None:
        colormap = pyplot().get_cmap(cmap).with_extremes(bad="black")
    artist = axis.imshow(shown, origin="lower", extent=extent, cmap=colormap, vmin=vmin, vmax=vmax,
                         interpolation="nearest")
    axis.set_title(title, fontsize=10)
    axis.set_xlabel("x (m); the robot's base is at x = 0, to the left", fontsize=9)
    axis.set_ylabel("y (m)")
    resolution = (bounds.x[1] - bounds.x[0]) / size
    top = axis.secondary_xaxis("top", functions=(lambda x: (x - bounds.x[0]) / resolution,
                                                 lambda c: bounds.x[0] + c * resolution))
    top.set_xlabel("pixel column", fontsize=8)
    right = axis.secondary_yaxis("right", functions=(lambda y: (y - bounds.y[0]) / resolution,
                                                     lambda r: bounds.y[0] + r * resolution))
    right.set_ylabel("pixel row", fontsize=8)
    for side in (top, right):
        side.tick_params(labelsize=7)
    if colorbar is not None and figure is not None:
        bar = figure.colorbar(artist, ax=axis, fraction=0.046, pad=0.2)
        bar.set_label(colorbar)
    return artist


def draw_world_action(axis: Any, primitive: str, x: float, y: float, angle: float, push_distance: float = 0.05) -> None:
    """A push as an arrow of its length along ``angle``; a grasp as the line the fingertips close
    along (the hand's opening) with the fingers at its ends. World metres, ``angle`` CCW from +x."""
    dx, dy = math.cos(angle), math.sin(angle)
    axis.plot([x], [y], marker="o", markersize=6, markerfacecolor="none", markeredgecolor=ACTION_COLOR, markeredgewidth=1.5)
    if primitive == "push":
        axis.annotate("", xy=(x + dx * push_distance, y + dy * push_distance), xytext=(x, y),
                      arrowprops={"arrowstyle": "-|>", "color": ACTION_COLOR, "lw": 2})
        return
    half = FINGER_OPENING / 2
    ends = [(x - dx * half, y - dy * half), (x + dx * half, y + dy * half)]
    axis.plot([ends[0][0], ends[1][0]], [ends[0][1], ends[1][1]], color=ACTION_COLOR, lw=1.5)
    finger = 0.012
    for ex, ey in ends:
        axis.plot([ex - dy * finger, ex + dy * finger], [ey + dx * finger, ey - dx * finger], color=ACTION_COLOR, lw=4,
                  solid_capstyle="butt")


def camera_panels(axes: Sequence[Any], figure: Any, rgb: np.ndarray, depth: np.ndarray, far: float, name: str) -> None:
    """A camera's RGB image and depth (m, with a colour bar) as that camera sees them."""
    axes[0].imshow(rgb)
    axes[0].set_title(f"{name} camera: RGB (its own view)", fontsize=10)
    finite = depth < far * 0.999
    shown = np.ma.masked_where(~finite, depth)
    artist = axes[1].imshow(shown, cmap="viridis_r")
    axes[1].set_title(f"{name} camera: depth", fontsize=10)
    figure.colorbar(artist, ax=axes[1], fraction=0.046, pad=0.04).set_label("distance from the camera (m)")
    for axis in axes:
        axis.set_xlabel("image column (px)")
        axis.set_ylabel("image row (px)")
