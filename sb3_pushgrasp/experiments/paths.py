"""How run files name paths: relative to the working directory where they lie below it, so that
committed ``run.json`` and evaluation files name no machine paths."""

from __future__ import annotations

import os

__all__ = ["portable_path", "same_file_path"]


def portable_path(path: str) -> str:
    """``path`` relative to the working directory when it lies below it, else absolute."""
    absolute = os.path.abspath(path)
    relative = os.path.relpath(absolute)
    return absolute if relative.startswith(os.pardir) else relative


def same_file_path(recorded: object, path: str) -> bool:
    """Whether a path a run file recorded (relative to the working directory, or absolute as
    written before :func:`portable_path`) names ``path``, also through a linked folder (a sweep
    that links a run made elsewhere reuses the evaluations made there)."""
    return isinstance(recorded, str) and os.path.realpath(recorded) == os.path.realpath(path)
