"""Heightmap-shaped arrays drawn as the table is seen from above (OpenCV, no GUI).

A heightmap's row ``i`` grows with world y and its column ``j`` with world x (docs/design.md §3), so an
array shown as is puts +y downward: a mirror image of the table seen from above. Every picture of
a map goes through :func:`top_down` (+x to the right, +y up, the robot's base on the left) and
draws actions with :func:`draw_action`, so a counter-clockwise angle appears counter-clockwise.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["display_direction", "display_point", "draw_action", "top_down"]

ACTION_COLOR = (255, 40, 40)  # RGB
FINGER_OPENING = 0.085  # metres between the open fingertips, drawn across a grasp


def top_down(image: np.ndarray) -> np.ndarray:
    """``(S, S[, C])`` array indexed (row, col) -> the same seen from above (rows flipped: +y up)."""
    return np.ascontiguousarray(image[::-1])


def display_point(row: float, col: float, size: int, scale: float) -> tuple[int, int]:
    """Display ``(x, y)`` in an image of ``size * scale`` pixels of heightmap pixel ``(row, col)``'s centre."""
    return round((col + 0.5) * scale), round((size - row - 0.5) * scale)


def display_direction(angle: float) -> tuple[float, float]:
    """Display ``(dx, dy)`` of world direction ``(cos angle, sin angle)`` (+y up: dy = -sin)."""
    return math.cos(angle), -math.sin(angle)


def draw_action(image: np.ndarray, primitive: str, row: int, col: int, angle: float, size: int,
                resolution: float, push_distance: float = 0.05, color: tuple[int, int, int] = ACTION_COLOR) -> np.ndarray:
    """Draw an action on a top-down picture (a copy): a push as an arrow of its length along its
    direction, a grasp as the line the fingertips close along with the two fingers at its ends.

    :param image: ``(N, N, 3)`` RGB drawn with :func:`top_down`, N = ``size`` x an integer-ish scale.
    :param resolution: metres per heightmap pixel, to draw lengths to scale.
    """
    image = image.copy()
    scale = image.shape[0] / size
    cx, cy = display_point(row, col, size, scale)
    dx, dy = display_direction(angle)
    thickness = max(1, image.shape[0] // 180)
    cv2.circle(image, (cx, cy), max(3, image.shape[0] // 70), color, thickness, cv2.LINE_AA)
    if primitive == "push":
        length = push_distance / resolution * scale
        tip = (round(cx + dx * length), round(cy + dy * length))
        cv2.arrowedLine(image, (cx, cy), tip, color, thickness + 1, cv2.LINE_AA, tipLength=0.25)
        return image
    half = FINGER_OPENING / 2 / resolution * scale
    ends = [(cx - dx * half, cy - dy * half), (cx + dx * half, cy + dy * half)]
    cv2.line(image, *[(round(x), round(y)) for x, y in ends], color, thickness, cv2.LINE_AA)
    finger = half * 0.35  # the fingers, drawn across the closing line
    for x, y in ends:
        a = (round(x + dy * finger), round(y - dx * finger))
        b = (round(x - dy * finger), round(y + dx * finger))
        cv2.line(image, a, b, color, thickness + 2, cv2.LINE_AA)
    return image
