"""Whether the scene changed between two height maps: the env's criterion (docs/design.md §6),
which the env's push reward and the failure memory both read. Pure NumPy."""

from __future__ import annotations

import numpy as np

__all__ = ["CHANGE_HEIGHT", "change_threshold_pixels", "changed_pixels"]

CHANGE_HEIGHT = 0.01  # metres: a pixel whose height moved more than this changed


def change_threshold_pixels(heightmap_size: int) -> int:
    """Changed pixels that count as 'the scene changed': 300 at 224 x 224, scaled by area."""
    return max(1, round(300 * (heightmap_size / 224) ** 2))


def changed_pixels(before: np.ndarray, after: np.ndarray) -> int:
    """Pixels whose height moved by more than ``CHANGE_HEIGHT`` between two height maps of one shape."""
    return int(np.count_nonzero(np.abs(after - before) > CHANGE_HEIGHT))
