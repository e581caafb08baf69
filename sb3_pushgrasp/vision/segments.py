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
    def pairs(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # (pixel, next pixel) along axis, trailing axes
        n = a.shape[-2 + axis]
        return np.take(a, range(n - 1), axis=axis - 2), np.take(a, range(1, n), axis=axis - 2)

    (h0, h1), (c0, c1), (o0, o1) = pairs(height), pairs(color), pairs(occupied)
    same = (np.abs(h1 - h0) < SAME_HEIGHT) & (np.abs(c1 - c0).max(axis=0) < SAME_COLOR) & o0 & o1
    pad = [(0, 0), (0, 0)]
    pad[axis] = (0, 1)
    return np.pad(same, pad)


def label_segments(height: np.ndarray, color: np.ndarray, resolution: float) -> np.ndarray:
    """``(S, S)`` int labels: 0 for the table and for dropped specks, 1..N for segments (largest first).

    :param height: ``(S, S)`` metres above the table.
    :param color: ``(3, S, S)`` uint8, as the env's ``"color"`` observation.
    :param resolution: metres per pixel.
    """
    if height.ndim != 2 or color.shape != (3, *height.shape):
        raise ValueError(f"label_segments needs height (S, S) and color (3, S, S); got {height.shape} and {color.shape}")
    size = height.size
    occupied = height > OCCUPIED_HEIGHT
    color = color.astype(np.int16)
    index = np.arange(size).reshape(height.shape)
    rows, cols = [], []
    for axis, offset in ((0, height.shape[1]), (1, 1)):
        joined = _joined(height, color, occupied, axis).reshape(-1)
        rows.append(index.reshape(-1)[joined])
        cols.append(index.reshape(-1)[joined] + offset)
    first, second = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(first), dtype=np.int8), (first, second)), shape=(size, size))
    _, component = connected_components(graph, directed=False)
    component = np.where(occupied.reshape(-1), component + 1, 0)
    ids, areas = np.unique(component[component > 0], return_counts=True)
    kept = ids[areas * resolution**2 >= MIN_SEGMENT_AREA]
    kept = kept[np.argsort(-areas[np.isin(ids, kept)], kind="stable")]
    lookup = np.zeros(component.max() + 1, dtype=np.int64)
    lookup[kept] = np.arange(1, len(kept) + 1)
    return lookup[component].reshape(height.shape)
