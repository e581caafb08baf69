"""A test hook that kills its own training process with SIGKILL at a chosen point, as a power cut
or an OOM kill would: between two actions, or inside one of the run's file writes.

The config names ``crash.CrashWhere`` as its callback; it does nothing unless the environment
variable ``SB3_PUSHGRASP_TEST_CRASH`` says where to die:

- ``step:N``: after action N (between checkpoints);
- ``mid_write:NAME``: half of file NAME's bytes are in ``NAME.partial`` and on disk (any file the
  run writes atomically: a checkpoint's, ``run.json``, the CSV cut-backs, ``model.zip``);
- ``before_write:NAME``: before NAME is written at all;
- ``before_publish:NAME``: a checkpoint's partial files are all written, NAME not yet renamed;
- ``before_prune:``: a checkpoint is complete, older replay buffers not yet pruned.

And one that does not kill: ``fill_disk:N:FOLDER``: after action N, a file in FOLDER fills its
file system to within :data:`LEFT_FREE` bytes (the run's logs still fit, a checkpoint does not).

The patches go in when the callback is made, before the run writes anything.
"""

from __future__ import annotations

import io
import os
import signal
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback

import sb3_pushgrasp.experiments.checkpoint_files as checkpoint_files
import sb3_pushgrasp.experiments.checkpoints as checkpoints
import sb3_pushgrasp.files as files

VARIABLE = "SB3_PUSHGRASP_TEST_CRASH"
LEFT_FREE = 256 * 1024  # bytes


def fill_disk(folder: str) -> None:
    """Fill ``folder``'s file system to within :data:`LEFT_FREE` bytes with ``filler.bin``."""
    stats = os.statvfs(folder)
    size = stats.f_bavail * stats.f_frsize - LEFT_FREE
    with open(os.path.join(folder, "filler.bin"), "wb") as handle:
        for _ in range(max(size, 0) // (1 << 20)):  # bounded: the free space in MiB
            handle.write(bytes(1 << 20))
        handle.write(bytes(max(size, 0) % (1 << 20)))


def die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def _crashing_write(original, kind: str, name: str):
    def write_atomically(path, write, publish_now=True):
        if Path(path).name == name and kind == "before_write":
            die()
        if Path(path).name == name and kind == "mid_write":
            buffer = io.BytesIO()
            write(buffer)
            data = buffer.getvalue()
            with open(files.partial_path(path), "wb") as handle:
                handle.write(data[: len(data) // 2])
                handle.flush()
                os.fsync(handle.fileno())
            die()
        return original(path, write, publish_now)

    return write_atomically


def _crashing_publish(original, name: str):
    def publish(temporary, path):
        if Path(path).name == name:
            die()
        return original(temporary, path)

    return publish


def _crashing_prune(original):
    def prune_replay_buffers(folder, keep):
        die()
        return original(folder, keep)

    return prune_replay_buffers


def install(kind: str, argument: str) -> None:
    """Patch the run's file writes to die at ``kind:argument`` (module docstring)."""
    if kind in ("mid_write", "before_write"):
        files.write_atomically = _crashing_write(files.write_atomically, kind, argument)
        checkpoint_files.write_atomically = _crashing_write(checkpoint_files.write_atomically, kind, argument)
    elif kind == "before_publish":
        checkpoint_files.publish = _crashing_publish(checkpoint_files.publish, argument)
    elif kind == "before_prune":
        checkpoints.prune_replay_buffers = _crashing_prune(checkpoints.prune_replay_buffers)
    elif kind not in ("step", "fill_disk"):
        raise ValueError(f"{VARIABLE}: unknown crash point {kind!r}")


class CrashWhere(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        kind, _, argument = os.environ.get(VARIABLE, "").partition(":")
        self.die_at_step = int(argument) if kind == "step" else None
        self.fill_at_step, _, self.fill_folder = argument.partition(":") if kind == "fill_disk" else (None, "", "")
        if kind:
            install(kind, argument)

    def _on_step(self) -> bool:
        if self.num_timesteps == self.die_at_step:
            die()
        if self.fill_at_step is not None and self.num_timesteps == int(self.fill_at_step):
            fill_disk(self.fill_folder)
        return True
