"""The trained model shipped with the package (used when a command gets no ``--model``)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["SHIPPED_MODEL", "shipped_model"]

SHIPPED_MODEL = Path(__file__).resolve().parents[1] / "models" / "pushgrasp_fast.zip"


def shipped_model() -> str:
    """Path of the shipped fast-profile model; ``ValueError`` while none is shipped."""
    if not SHIPPED_MODEL.is_file():
        raise ValueError(f"no shipped model at {SHIPPED_MODEL}: pass --model PATH (train one with `sb3-pushgrasp train`)")
    return str(SHIPPED_MODEL)
