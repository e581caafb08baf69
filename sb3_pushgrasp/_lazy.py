"""Light start-up: public names loaded on first use; PyBullet's C start-up noise kept quiet.

``import sb3_pushgrasp`` must stay cheap (the command line's ``--help`` answers in well under two
seconds), so it imports neither torch nor PyBullet. The names it offers load on first access
(PEP 562).
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import os
import sys
from collections.abc import Iterator
from typing import Any

__all__ = ["lazy_attribute", "quiet_output"]


def lazy_attribute(package: str, names: dict[str, str], name: str) -> Any:
    """``getattr`` of ``names[name]``'s module for a package's ``__getattr__``; AttributeError otherwise."""
    if name not in names:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    return getattr(importlib.import_module(names[name]), name)


def _flush_c_stdout() -> None:
    """Flush the C library's stdout buffer, where PyBullet's ``printf`` output waits."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def quiet_output() -> Iterator[None]:
    """Send file descriptors 1 and 2 to the null device for the block: PyBullet's C code prints
    its build time (stderr) on import and ``argv[0]=`` (stdout) on connecting, past Python's
    ``sys.stdout``. Python exceptions raised inside still propagate and print afterwards."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no such file descriptors (some embedded interpreters): nothing to hide
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
        yield
    finally:
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        _flush_c_stdout()
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
