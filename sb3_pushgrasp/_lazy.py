"""Light start-up: public names loaded on first use, SB3's policy alias added when SB3 loads.

``import sb3_pushgrasp`` must stay cheap (the command line's ``--help`` answers in well under two
seconds), so it imports neither torch nor PyBullet. The names it offers load on first access
(PEP 562), and the ``"PushGraspPolicy"`` alias is put into ``DQN.policy_aliases`` as soon as
``stable_baselines3`` has finished importing, whether before or after this package.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
from collections.abc import Iterator
from types import ModuleType
from typing import Any

__all__ = ["lazy_attribute", "quiet_output", "register_policy_alias"]

SB3 = "stable_baselines3"


def lazy_attribute(package: str, names: dict[str, str], name: str) -> Any:
    """``getattr`` of ``names[name]``'s module for a package's ``__getattr__``; AttributeError otherwise."""
    if name not in names:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    return getattr(importlib.import_module(names[name]), name)


def _policies_loading() -> bool:
    """Whether a module of ``sb3_pushgrasp.policies`` is being imported right now (it loaded SB3)."""
    return any(getattr(getattr(module, "__spec__", None), "_initializing", False)
               for name, module in list(sys.modules.items()) if name.startswith("sb3_pushgrasp.policies"))


def _add_alias() -> None:
    """Import the policy, which adds its alias; where SB3 was loaded by one of our policy modules
    mid-import, that import goes on to load the policy module, which adds the alias itself."""
    if not _policies_loading():
        importlib.import_module("sb3_pushgrasp.policies.policy")


class _AliasLoader(importlib.abc.Loader):
    """Runs SB3's own loader, then adds the alias."""

    def __init__(self, loader: importlib.abc.Loader) -> None:
        self.loader = loader

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self.loader.exec_module(module)  # type: ignore[attr-defined]
        _add_alias()


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds ``stable_baselines3`` with the other finders and wraps its loader; once only."""

    def find_spec(self, fullname: str, path: Any, target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != SB3:
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _AliasLoader(spec.loader)
        return spec


def register_policy_alias() -> None:
    """``DQN("PushGraspPolicy", env)``: now if SB3 is loaded, else the moment it loads."""
    if SB3 in sys.modules:
        _add_alias()
    elif not any(isinstance(finder, _AliasFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())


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
