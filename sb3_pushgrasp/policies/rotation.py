"""Pad, rotate and un-rotate image batches for the rotated-input Q-network (docs/design.md §3, §7).

Heightmap axes: column j grows with world x, row i with world y. A world direction at angle
``theta`` (counter-clockwise from +x seen from above) is the image direction
``(d_col, d_row) = (cos theta, sin theta)``. :func:`rotate` turns a batch so that, for every
rotation r, direction ``theta_r`` of the original lies along +column of the rotated copy: one
network then scores "push / grasp along +column" for all angles, and :func:`unrotate` maps its
output back onto the original pixels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import torch
import torch.nn.functional as F

__all__ = ["crop_center", "pad_to_diagonal", "padded_size", "rotate", "rotation_grid", "unrotate"]

# Sampling grids are computed once per (R, size, device, direction) and reused: a network's
# rotations are always the same R angles, so each call only picks rows of the table.
_TABLES = 32  # tables kept


def padded_size(size: int, multiple: int = 32) -> int:
    """Smallest multiple of ``multiple`` that holds the diagonal of a ``size`` x ``size`` image."""
    if size < 1 or multiple < 1:
        raise ValueError(f"size and multiple must be positive, got {size} and {multiple}")
    return int(math.ceil(size * math.sqrt(2.0) / multiple) * multiple)


def pad_to_diagonal(images: torch.Tensor, multiple: int = 32) -> tuple[torch.Tensor, int]:
    """Zero-pad ``(B, C, S, S)`` images, centred, to ``(B, C, D, D)`` with D from :func:`padded_size`.

    :return: the padded batch and the padding before the image on each axis (pixels).
    """
    size = images.shape[-1]
    if images.shape[-2] != size:
        raise ValueError(f"images must be square (B, C, S, S), got shape {tuple(images.shape)}")
    total = padded_size(size, multiple) - size
    before = total // 2
    return F.pad(images, (before, total - before, before, total - before)), before


def crop_center(images: torch.Tensor, size: int, before: int) -> torch.Tensor:
    """Undo :func:`pad_to_diagonal`: ``(B, C, D, D)`` -> ``(B, C, size, size)``."""
    return images[..., before:before + size, before:before + size]


def rotation_grid(angles: torch.Tensor, size: int, inverse: bool = False) -> torch.Tensor:
    """Sampling grids ``(N, size, size, 2)`` for ``grid_sample``.

    Forward (``inverse=False``): output pixel ``p`` samples input ``R(theta) p`` about the centre,
    so input direction ``theta`` lands on output +column. ``inverse=True`` samples ``R(-theta) p``.
    """
    signed = -angles if inverse else angles
    cos, sin = torch.cos(signed), torch.sin(signed)
    zero = torch.zeros_like(cos)
    # (x, y) = (column, row) in normalised coordinates; R = [[cos, -sin], [sin, cos]].
    theta = torch.stack([torch.stack([cos, -sin, zero], -1), torch.stack([sin, cos, zero], -1)], -2)
    return F.affine_grid(theta, [len(angles), 1, size, size], align_corners=False)


def _angles(rotations: Sequence[int] | torch.Tensor, num_rotations: int, device: torch.device) -> torch.Tensor:
    index = torch.as_tensor(rotations, dtype=torch.float32, device=device)
    return 2.0 * math.pi * index / num_rotations


@lru_cache(maxsize=_TABLES)
def _grid_table(num_rotations: int, size: int, device: torch.device, inverse: bool,
                crop: tuple[int, int] | None = None) -> torch.Tensor:
    """:func:`rotation_grid` of every rotation index ``0 .. R-1``: ``(R, size, size, 2)`` float32;
    with ``crop = (before, length)`` only its rows and columns ``before .. before + length - 1``."""
    with torch.inference_mode(False), torch.no_grad():  # an ordinary tensor, usable in any mode
        table = rotation_grid(_angles(list(range(num_rotations)), num_rotations, device), size, inverse)
        if crop is not None:
            before, length = crop
            table = table[:, before:before + length, before:before + length].contiguous()
        return table


def _table_rows(table: torch.Tensor, rotations: Sequence[int] | torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
    """The grids of ``rotations`` (indices modulo R) from a table, in ``dtype``. Where they are
    every row in order (a full inference of one observation), the table itself: no copy."""
    num_rotations = table.shape[0]
    index = torch.as_tensor(rotations, dtype=torch.long, device=table.device).reshape(-1) % num_rotations
    if len(index) == num_rotations and torch.equal(index, torch.arange(num_rotations, device=table.device)):
        return table.to(dtype)
    return table[index].to(dtype)


def rotate(images: torch.Tensor, rotations: Sequence[int] | torch.Tensor, num_rotations: int,
           mode: str = "nearest") -> torch.Tensor:
    """Rotate each image of ``(N, C, D, D)`` by its rotation index (one index per image).

    :param rotations: ``N`` rotation indices r; image n is turned so that direction
        ``2 pi r_n / R`` lies along +column.
    :param mode: ``grid_sample`` interpolation; ``"nearest"`` keeps heights and colours exact.
    """
    grid = _table_rows(_grid_table(num_rotations, images.shape[-1], images.device, False), rotations, images.dtype)
    return F.grid_sample(images, grid, mode=mode, padding_mode="zeros", align_corners=False)


def unrotate(maps: torch.Tensor, rotations: Sequence[int] | torch.Tensor, num_rotations: int,
             mode: str = "bilinear", crop: tuple[int, int] | None = None) -> torch.Tensor:
    """Inverse of :func:`rotate` for network outputs ``(N, C, D, D)``: back onto the original pixels.

    :param crop: ``(before, size)``: sample only the centre crop ``(N, C, size, size)`` that
        :func:`crop_center` would cut from the whole result (the same values, fewer samples).
    """
    if crop is not None and not (crop[0] >= 0 and crop[1] >= 1 and crop[0] + crop[1] <= maps.shape[-1]):
        raise ValueError(f"crop (before, size) = {crop!r} does not fit maps of side {maps.shape[-1]}")
    table = _grid_table(num_rotations, maps.shape[-1], maps.device, True, None if crop is None else tuple(crop))
    grid = _table_rows(table, rotations, maps.dtype)
    return F.grid_sample(maps, grid, mode=mode, padding_mode="zeros", align_corners=False)
