"""What the benchmarks share: one clock for every timing, and another revision's package to time
or compare against. The scripts sit side by side in ``benchmarks/`` and import this by name."""

from __future__ import annotations

import io
import re
import statistics
import subprocess
import tarfile
import time
from collections.abc import Callable
from pathlib import Path

__all__ = ["RENAMED", "REPOSITORY", "Clock", "export_package", "median_seconds", "paired_times", "seconds_of",
           "synchronize"]

REPOSITORY = Path(__file__).resolve().parents[1]
RENAMED = "sb3_pushgrasp_against"  # the package of --against REF, renamed so both load in one process


def synchronize(device: str = "cpu") -> None:
    """Wait for the GPU's queued work where ``device`` is CUDA (a clock read before it lies)."""
    if device.startswith("cuda"):
        import torch

        torch.cuda.synchronize()


class Clock:
    """Wall seconds between reads, CUDA synchronised at each: ``clock = Clock(); ...; a = clock.split()``."""

    def __init__(self, device: str = "cpu") -> None:
        self.device = device
        synchronize(device)
        self._last = time.perf_counter()

    def split(self) -> float:
        """Seconds since the clock started or was last split."""
        synchronize(self.device)
        now = time.perf_counter()
        seconds, self._last = now - self._last, now
        return seconds


def seconds_of(function: Callable[..., object], *args: object, device: str = "cpu", **kwargs: object) -> float:
    """Wall seconds of one call ``function(*args, **kwargs)``."""
    clock = Clock(device)
    function(*args, **kwargs)
    return clock.split()


def median_seconds(function: Callable[[], object], repeats: int, device: str = "cpu") -> float:
    """Median wall seconds of ``function`` over ``repeats`` calls after one warm-up call (oneDNN and
    cuDNN pick kernels per shape)."""
    function()
    return statistics.median(seconds_of(function, device=device) for _ in range(repeats))


def paired_times(functions: dict[str, Callable[[], object]], repeats: int, device: str = "cpu") -> dict[str, list[float]]:
    """Wall seconds of each function over ``repeats`` rounds, the functions called one right after
    the other in every round (after one warm-up call each; every other round in reverse order, so
    none always goes first), so a round's ratio compares them on the same machine state: this
    CPU's speed drifts by up to 3x within minutes."""
    for function in functions.values():
        function()
    times: dict[str, list[float]] = {name: [] for name in functions}
    for round_index in range(repeats):
        for name, function in list(functions.items())[::1 if round_index % 2 == 0 else -1]:
            times[name].append(seconds_of(function, device=device))
    return times


def export_package(ref: str, folder: Path) -> None:
    """``sb3_pushgrasp/`` as of ``ref`` into ``folder / RENAMED``, its imports renamed to match."""
    archive = subprocess.run(["git", "archive", "--format=tar", ref, "sb3_pushgrasp"], cwd=REPOSITORY,
                             capture_output=True, check=False)
    if archive.returncode:
        raise SystemExit(f"git archive of {ref!r} failed: {archive.stderr.decode().strip()}")
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(folder, filter="data")
    (folder / "sb3_pushgrasp").rename(folder / RENAMED)
    for path in (folder / RENAMED).rglob("*.py"):
        path.write_text(re.sub(r"\bsb3_pushgrasp\b", RENAMED, path.read_text()))
