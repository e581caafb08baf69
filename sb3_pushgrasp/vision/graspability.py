"""Graspability from a height map: where could a Franka Hand's open fingers land beside an object?

Pure NumPy on the top-down height map (docs/design.md §6a). A pair (rotation r, pixel p)
is *graspable* when p is occupied (higher than ``OCCUPIED_HEIGHT``) and, with the fingers closing
along ``2 pi r / R`` (counter-clockwise from +x, the codec's convention), both pads of the open hand
would land on nothing higher than the fingertips' target: ``max(h(p) - grasp_depth, min_depth)``.
Each pad is a ``pad_thickness`` x ``pad_width`` rectangle beginning ``opening / 2`` from p. A push
that frees the space the fingers need raises the count of graspable pairs.
"""

from __future__ import annotations

import math

import numpy as np

from sb3_pushgrasp.vision.heightmap import OCCUPIED_HEIGHT

__all__ = ["GRASP_DEPTH", "HAND_OPENING", "MIN_GRASP_DEPTH", "PAD_THICKNESS", "PAD_WIDTH", "graspable_pairs",
           "pad_footprint"]

GRASP_DEPTH = 0.03  # the fingertips' target below the surface at p, metres (as the env grasps)
MIN_GRASP_DEPTH = 0.01  # ... and never lower than this above the table
HAND_OPENING = 0.08  # metres between the open pads (0.04 per finger)
PAD_THICKNESS = 0.014  # a pad's extent along the closing axis, metres
PAD_WIDTH = 0.021  # ... and across it


def pad_footprint(angle: float, resolution: float, opening: float = HAND_OPENING, thickness: float = PAD_THICKNESS,
                  width: float = PAD_WIDTH) -> np.ndarray:
    """Boolean kernel ``(K, K)`` (K odd, centred on p) of the pixels under both open pads when the
    fingers close along ``angle`` (radians); rows are +y, columns +x, ``resolution`` metres per pixel."""
    reach = opening / 2 + thickness
    half = math.ceil(math.hypot(reach, width / 2) / resolution) + 1
    offsets = np.arange(-half, half + 1) * resolution
    dy, dx = np.meshgrid(offsets, offsets, indexing="ij")
    along = dx * math.cos(angle) + dy * math.sin(angle)
    across = -dx * math.sin(angle) + dy * math.cos(angle)
    return (np.abs(along) >= opening / 2) & (np.abs(along) <= reach) & (np.abs(across) <= width / 2)


def graspable_pairs(height: np.ndarray, resolution: float, num_rotations: int, grasp_depth: float = GRASP_DEPTH,
                    min_depth: float = MIN_GRASP_DEPTH, occupied: float = OCCUPIED_HEIGHT,
                    thickness: float = PAD_THICKNESS, width: float = PAD_WIDTH) -> np.ndarray:
    """Boolean ``(R, S, S)``: which (rotation, pixel) pairs of ``height`` ``(S, S)`` (metres above
    the table) are graspable. Beyond the map the table is taken as bare (height 0). Only occupied
    pixels are looked at (a gather of the heights under the pads for each), so the cost follows the
    objects, not the map. ``thickness`` and ``width``: the pads' extents, metres (smaller ones give
    a lenient measure, as the scene oracles use)."""
    height = np.asarray(height, dtype=np.float32)
    rows, cols = np.nonzero(height > occupied)
    out = np.zeros((num_rotations, *height.shape), dtype=bool)
    if len(rows) == 0:
        return out
    target = np.maximum(height[rows, cols] - grasp_depth, min_depth)
    kernels = [pad_footprint(2 * math.pi * r / num_rotations, resolution, thickness=thickness, width=width)
               for r in range(num_rotations)]
    half = max(k.shape[0] for k in kernels) // 2
    padded = np.pad(height, half)  # zeros: the bare table beyond the map
    for rotation, kernel in enumerate(kernels):
        centre = kernel.shape[0] // 2
        d_rows, d_cols = np.nonzero(kernel)
        under_pads = padded[rows[:, None] + (d_rows - centre + half), cols[:, None] + (d_cols - centre + half)].max(axis=1)
        out[rotation, rows, cols] = under_pads <= target
    return out
