"""Flat discrete actions <-> (primitive, rotation, row, col), shared by the env and the policy.

Flat index ``a = ((p * R + r) * H + i) * W + j`` (docs/design.md §3): the order of a network output
``(B, P, R, H, W).flatten(1)``. Rotation ``r`` means the angle ``2 pi r / R``, counter-clockwise
from world +x seen from above.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["PRIMITIVE_NAMES", "ActionCodec", "DecodedAction"]

PRIMITIVE_NAMES = ("push", "grasp")


@dataclass(frozen=True)
class DecodedAction:
    """One action: primitive name and index, rotation index, heightmap pixel (row, col)."""

    primitive: str
    primitive_index: int
    rotation: int
    row: int
    col: int


class ActionCodec:
    """Flat index codec for ``len(primitives) x num_rotations x height x width`` actions.

    :param primitives: primitive names in index order, a subset of ``("push", "grasp")``.
    :param num_rotations: R, angles ``2 pi r / R``.
    :param height, width: heightmap pixels.
    """

    def __init__(self, primitives: Sequence[str], num_rotations: int, height: int, width: int) -> None:
        primitives = tuple(primitives)
        unknown = [p for p in primitives if p not in PRIMITIVE_NAMES]
        if not primitives or unknown or len(set(primitives)) != len(primitives):
            raise ValueError(f"primitives must be distinct names from {PRIMITIVE_NAMES}, got {primitives!r}")
        for name, value in (("num_rotations", num_rotations), ("height", height), ("width", width)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        self.primitives = primitives
        self.num_rotations = int(num_rotations)
        self.height = int(height)
        self.width = int(width)

    @property
    def n(self) -> int:
        """Number of actions, ``P * R * H * W``."""
        return len(self.primitives) * self.num_rotations * self.height * self.width

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """``(P, R, H, W)``: the Q map layout whose flattening is the action index."""
        return (len(self.primitives), self.num_rotations, self.height, self.width)

    @property
    def pixels(self) -> int:
        """Pixels per rotation map, ``H * W``."""
        return self.height * self.width

    def split(self, flat: Any) -> tuple[Any, Any, Any]:
        """``(primitive index, rotation, flat pixel index row * W + col)`` of flat indices, unchecked:
        Python ints, NumPy or torch integer arrays alike (floor division and remainder only)."""
        rest, pixel = flat // self.pixels, flat % self.pixels
        return rest // self.num_rotations, rest % self.num_rotations, pixel

    def join(self, primitive: Any, rotation: Any, pixel: Any) -> Any:
        """Flat indices of primitive indices, rotations and flat pixel indices (the inverse of
        :meth:`split`), unchecked, for ints, NumPy or torch integer arrays alike."""
        return (primitive * self.num_rotations + rotation) * self.pixels + pixel

    def angle(self, rotation: int) -> float:
        """Angle of rotation index ``r``: ``2 pi r / R`` radians."""
        return 2.0 * math.pi * rotation / self.num_rotations

    def primitive_index(self, primitive: str | int) -> int:
        if isinstance(primitive, str):
            if primitive not in self.primitives:
                raise ValueError(f"unknown primitive {primitive!r}; this codec has {self.primitives}")
            return self.primitives.index(primitive)
        if not 0 <= int(primitive) < len(self.primitives):
            raise ValueError(f"primitive index {primitive!r} out of range [0, {len(self.primitives)})")
        return int(primitive)

    def encode(self, primitive: str | int, rotation: int, row: int, col: int) -> int:
        """Flat index of (primitive name or index, rotation, row, col)."""
        p = self.primitive_index(primitive)
        for name, value, high in (("rotation", rotation, self.num_rotations), ("row", row, self.height),
                                  ("col", col, self.width)):
            if not 0 <= int(value) < high:
                raise ValueError(f"{name} {value!r} out of range [0, {high})")
        return ((p * self.num_rotations + int(rotation)) * self.height + int(row)) * self.width + int(col)

    def validate(self, action: object) -> int:
        """The action as a Python int, or ``ValueError`` naming the allowed range.

        Accepted: an integer (Python or NumPy) or an integer array of shape ``()`` or ``(1,)``.
        """
        allowed = f"an integer in [0, {self.n})"
        if isinstance(action, np.ndarray):
            if action.shape not in ((), (1,)):
                raise ValueError(f"action array must have shape () or (1,), got shape {action.shape}; expected {allowed}")
            if not np.issubdtype(action.dtype, np.integer):
                raise ValueError(f"action {action!r} must be {allowed}, got dtype {action.dtype}")
            action = action.reshape(()).item()
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
            raise ValueError(f"action {action!r} must be {allowed}, got {type(action).__name__}")
        if not 0 <= int(action) < self.n:
            raise ValueError(f"action {action!r} out of range: expected {allowed}")
        return int(action)

    def decode(self, action: object) -> DecodedAction:
        """(primitive, rotation, row, col) of a flat index; ``ValueError`` where it is invalid."""
        index = self.validate(action)
        rest, col = divmod(index, self.width)
        rest, row = divmod(rest, self.height)
        p, rotation = divmod(rest, self.num_rotations)
        return DecodedAction(self.primitives[p], p, rotation, row, col)
