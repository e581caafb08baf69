"""Objects told apart in a heightmap, from height and colour alone (docs/design.md §8).

Two neighbouring occupied pixels belong to one segment where their heights differ by less than
:data:`SAME_HEIGHT` and their colours by less than :data:`SAME_COLOR` in every channel; segments
smaller than :data:`MIN_SEGMENT_AREA` (the blend of colours along an edge) are dropped. Objects of
one colour pressed together stay one segment: the rule cannot see a seam it has no colour for.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from sb3_pushgrasp.vision.heightmap import OCCUPIED_HEIGHT

__all__ = ["MIN_SEGMENT_AREA", "SAME_COLOR", "SAME_HEIGHT", "label_segments"]

SAME_HEIGHT = 0.008  # metres between neighbouring pixels of one segment, at most
SAME_COLOR = 40  # 0-255 per channel between neighbouring pixels of one segment, at most
MIN_SEGMENT_AREA = 1.5e-4  # square metres (1.5 cm²): smaller segments are edges, not objects


def _joined(height: np.ndarray, color: np.ndarray, occupied: np.ndarray, axis: int) -> np.ndarray:
    """``(S, S)`` bool: the pixel and its next neighbour along ``axis`` (0: rows, 1: columns) join
    one segment; False in the last row or column."""
    ahead = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
    here = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
    same = ((np.abs(height[ahead] - height[here]) < SAME_HEIGHT) & occupied[ahead] & occupied[here]
            & (np.abs(color[(slice(None), *ahead)] - color[(slice(None), *here)]).max(axis=0) < SAME_COLOR))
    joined = np.zeros(height.shape, dtype=bool)
    joined[here] = same
    return joined


def label_segments(height: np.ndarray, color: np.ndarray, resolution: float) -> np.ndarray:
    """``(S, S)`` int labels: 0 for the table and for dropped specks, 1..N for segments (largest first).

    :param height: ``(S, S)`` metres above the table.
    :param color: ``(3, S, S)`` uint8, as the env's ``"color"`` observation.
    :param resolution: metres per pixel.
    """
    if height.ndim != 2 or color.shape != (3, *height.shape):
        raise ValueError(f"label_segments needs height (S, S) and color (3, S, S); got {height.shape} and {color.shape}")
    occupied = height > OCCUPIED_HEIGHT
    color = color.astype(np.int16)
    index = np.arange(height.size).reshape(height.shape)
    edges = [(index[joined], index[joined] + step)  # (pixel, its neighbour) of every joined pair
             for joined, step in ((_joined(height, color, occupied, 0), height.shape[1]),
                                  (_joined(height, color, occupied, 1), 1))]
    first, second = (np.concatenate(ends) for ends in zip(*edges, strict=True))
    graph = coo_matrix((np.ones(len(first), dtype=np.int8), (first, second)), shape=(height.size, height.size))
    _, component = connected_components(graph, directed=False)
    component = np.where(occupied.reshape(-1), component + 1, 0)
    ids, areas = np.unique(component[component > 0], return_counts=True)
    big = areas * resolution**2 >= MIN_SEGMENT_AREA
    kept = ids[big][np.argsort(-areas[big], kind="stable")]  # largest first
    lookup = np.zeros(component.max() + 1, dtype=np.int64)
    lookup[kept] = np.arange(1, len(kept) + 1)
    return lookup[component].reshape(height.shape)
