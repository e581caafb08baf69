"""Shared fixtures: tiny PyBullet worlds, headless."""

from __future__ import annotations

import os

import pytest
import torch

from sb3_pushgrasp.allocator import keep_heap
from sb3_pushgrasp.sim.tabletop import Tabletop

SMALL_IMAGE = (320, 240)
keep_heap()  # as the commands do: the tests train and play as users' runs do

if os.environ.get("PYTEST_XDIST_WORKER"):
    # pytest-xdist runs one worker per core (pyproject's addopts): one torch thread each, so the
    # workers do not fight over the cores. Subprocesses the tests start inherit OMP_NUM_THREADS.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    torch.set_num_threads(1)


@pytest.fixture
def table():
    """Dual rig, small cameras, 112 x 112 heightmap (4 mm per pixel)."""
    with Tabletop("dual", heightmap_size=112, camera_image_size=SMALL_IMAGE) as world:
        yield world


def add_object(world: Tabletop, name: str, shape: str, x: float, y: float, yaw: float = 0.0) -> int:
    """Put a catalogue shape on the table at (x, y) and let it settle; returns its body id."""
    return world.add_object(name, shape, x, y, yaw)


# The longest tests first (measured with --durations): pytest-xdist hands tests out in collection
# order, so one long test started last would keep the run waiting on one worker at the end.
RUN_FIRST = ("test_sweep.py::", "test_zoo.py::", "test_crash.py::test_killed", "test_hand.py::test_every_shape",
             "test_toolkit.py::test_generalization_and_ablation_commands")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: next((rank for rank, prefix in enumerate(RUN_FIRST)
                                      if item.nodeid.split("/")[-1].startswith(prefix)), len(RUN_FIRST)))
