"""The files of a run's checkpoints: names, writing them atomically with a manifest, telling a
complete checkpoint from a damaged or unfinished one, pruning old replay buffers, cutting the CSV
logs back to a checkpoint, and the resume state beside each model (what it holds:
:mod:`sb3_pushgrasp.experiments.checkpoints`).

A checkpoint of step N is ``model_<N>_steps.zip``, ``model_replay_buffer_<N>_steps.pkl`` and
``state_<N>_steps.pkl``, each written as ``<name>.partial`` and flushed to disk, then renamed into
place, and last ``manifest_<N>_steps.json`` (each file's size and SHA-256): a checkpoint is
complete when its manifest is there and every file matches it. A checkpoint without a manifest is
one whose write did not finish, unless it is older than every manifested one (made before
manifests existed), when it is checked as a whole zip file and loaded as it is.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import re
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_pushgrasp.files import (
    file_digest,
    numbered_folder,
    publish,
    read_json_object,
    write_atomically,
    write_text_atomically,
)

__all__ = ["CheckpointCheck", "CheckpointError", "ResumeState", "buffer_path", "check_checkpoints",
           "check_keep_buffers", "checkpoint_files", "count_lines", "latest_checkpoint", "manifest_path",
           "prune_replay_buffers", "read_state", "set_aside_after", "state_path", "truncate_lines",
           "write_checkpoint_files"]

CHECKPOINT_PATTERN = re.compile(r"^model_(\d+)_steps\.zip$")
BUFFER_PATTERN = re.compile(r"^model_replay_buffer_(\d+)_steps\.pkl$")
MANIFEST_PATTERN = re.compile(r"^manifest_(\d+)_steps\.json$")
STATE_PATTERN = re.compile(r"^state_(\d+)_steps\.pkl$")
FILE_PATTERNS = (CHECKPOINT_PATTERN, BUFFER_PATTERN, STATE_PATTERN, MANIFEST_PATTERN)
STATE_VERSION = 1
MANIFEST_VERSION = 1
FILE_ROLES = ("model", "replay_buffer", "state")  # written and published in this order, the manifest last


class CheckpointError(ValueError):
    """A checkpoint that cannot be written or resumed from; the message names the file and what to do."""


@dataclass
class ResumeState:
    """What a checkpoint needs beyond SB3's model and replay buffer (:mod:`~sb3_pushgrasp.experiments.checkpoints`)."""

    steps: int
    rng: dict[str, Any]
    metrics: dict[str, Any] | None
    monitor_lines: int
    episodes: list[dict[str, Any]]  # per env: {"start_state": ..., "actions": [int, ...]}
    version: int = STATE_VERSION


@dataclass
class CheckpointCheck:
    """What :func:`check_checkpoints` found of one checkpoint: ``problem`` is None where it is complete."""

    steps: int
    model: Path
    problem: str | None


def buffer_path(checkpoint: Path, steps: int) -> Path:
    """The replay buffer beside ``model_<steps>_steps.zip`` (named as SB3's ``CheckpointCallback`` names it)."""
    return checkpoint.with_name(f"model_replay_buffer_{steps}_steps.pkl")


def state_path(checkpoint: Path, steps: int) -> Path:
    return checkpoint.with_name(f"state_{steps}_steps.pkl")


def manifest_path(checkpoint: Path, steps: int) -> Path:
    return checkpoint.with_name(f"manifest_{steps}_steps.json")


def checkpoint_files(checkpoint: Path, steps: int) -> dict[str, Path]:
    """The files of the checkpoint whose model is ``checkpoint``, by role (:data:`FILE_ROLES`)."""
    return {"model": checkpoint, "replay_buffer": buffer_path(checkpoint, steps), "state": state_path(checkpoint, steps)}


# -- writing ----------------------------------------------------------------------------------------
def write_checkpoint_files(checkpoint: Path, steps: int, contents: dict[str, bytes]) -> None:
    """Write a checkpoint's files (``contents``: role -> bytes) so that it is whole or not there.

    Every file goes to ``<name>.partial`` and is flushed to disk; then they are renamed into place
    and the manifest (sizes and SHA-256 of each) is written last. On any error (a full disk) the
    partial files are removed and a :class:`CheckpointError` says what happened; earlier
    checkpoints are untouched."""
    targets = checkpoint_files(checkpoint, steps)
    written: dict[str, Path] = {}
    try:
        for role in FILE_ROLES:
            if role in contents:
                written[role] = write_atomically(targets[role], lambda handle, data=contents[role]: handle.write(data),
                                                 publish_now=False)
        files = {role: {"name": targets[role].name, "size": len(contents[role]),
                        "sha256": hashlib.sha256(contents[role]).hexdigest()} for role in written}
        for role, temporary in written.items():
            publish(temporary, targets[role])
        manifest = {"version": MANIFEST_VERSION, "steps": steps, "files": files, "package": _package_version()}
        write_text_atomically(manifest_path(checkpoint, steps), json.dumps(manifest, indent=1) + "\n")
    except OSError as error:
        for temporary in written.values():
            temporary.unlink(missing_ok=True)
        raise CheckpointError(f"could not write the checkpoint of step {steps} in {str(checkpoint.parent)!r}: "
                              f"{error}. Earlier checkpoints are intact; free space (or fix the folder) and run "
                              "the same command with --resume") from None


def _package_version() -> str:
    from sb3_pushgrasp import __version__

    return __version__


# -- checking -------------------------------------------------------------------------------------
def _read_manifest(path: Path, steps: int) -> tuple[dict[str, Any] | None, str | None]:
    """``(manifest, None)``, or ``(None, why it cannot be used)``."""
    try:
        manifest = read_json_object(path)
    except ValueError as error:
        return None, f"{path.name} is unreadable: {error}"
    if manifest.get("version") != MANIFEST_VERSION or manifest.get("steps") != steps:
        return None, f"{path.name} is not a version-{MANIFEST_VERSION} manifest of step {steps}"
    if not isinstance(manifest.get("files"), dict) or set(manifest["files"]) != set(FILE_ROLES):
        return None, f"{path.name} does not list the model, replay buffer and state"
    return manifest, None


def _file_problem(path: Path, expected: dict[str, Any]) -> str | None:
    """Why ``path`` does not match its manifest entry, or None."""
    if not path.exists():
        return f"{path.name} is missing (deleted, or pruned by --keep-buffers)"
    if (size := path.stat().st_size) != expected.get("size"):  # before hashing: a cut-short file costs no read
        return f"{path.name} has {size} bytes, its manifest {expected.get('size')} (cut short or replaced)"
    if file_digest(path)[1] != expected.get("sha256"):
        return f"{path.name} differs from its manifest's SHA-256 (corrupted)"
    return None


def _manifested_problem(model: Path, steps: int) -> str | None:
    manifest, problem = _read_manifest(manifest_path(model, steps), steps)
    if manifest is None:
        return problem
    for role, path in checkpoint_files(model, steps).items():
        if (problem := _file_problem(path, manifest["files"][role])) is not None:
            return problem
    return None


def _legacy_problem(model: Path) -> str | None:
    """A checkpoint from before manifests: its model must at least be a whole zip file."""
    try:
        with zipfile.ZipFile(model) as archive:
            broken = archive.testzip()
    except (OSError, zipfile.BadZipFile) as error:
        return f"{model.name} is not a whole zip file ({error})"
    return None if broken is None else f"{model.name} is damaged (member {broken!r} fails its CRC)"


def check_checkpoints(log_dir: str | os.PathLike) -> Iterator[CheckpointCheck]:
    """Every checkpoint in ``<log_dir>/checkpoints``, newest first, each checked (module docstring)
    only when the caller asks for it, so one that stops at the first complete one hashes no older."""
    folder = Path(log_dir) / "checkpoints"
    models = {int(m.group(1)): p for p in folder.glob("model_*_steps.zip") if (m := CHECKPOINT_PATTERN.match(p.name))}
    manifested = {int(m.group(1)) for p in folder.glob("manifest_*_steps.json") if (m := MANIFEST_PATTERN.match(p.name))}
    oldest_manifested = min(manifested, default=None)
    for steps in sorted(set(models) | manifested, reverse=True):  # a manifest without its model: that model is missing
        model = models.get(steps, folder / f"model_{steps}_steps.zip")
        if steps in manifested:
            yield CheckpointCheck(steps, model, _manifested_problem(model, steps))
        elif oldest_manifested is not None and steps >= oldest_manifested:
            yield CheckpointCheck(steps, model, f"{manifest_path(model, steps).name} is missing: the write of this "
                                                "checkpoint did not finish")
        else:  # made before manifests
            yield CheckpointCheck(steps, model, _legacy_problem(model))


def latest_checkpoint(log_dir: str | os.PathLike) -> tuple[int, Path] | None:
    """``(steps, model path)`` of the newest complete checkpoint in ``<log_dir>/checkpoints``, or None."""
    return next(((c.steps, c.model) for c in check_checkpoints(log_dir) if c.problem is None), None)


def set_aside_after(log_dir: str | os.PathLike, steps: int) -> Path | None:
    """Move the files of every checkpoint newer than ``steps`` (unfinished or damaged ones a resume
    from ``steps`` skipped) into ``checkpoints/set_aside_<k>/``; returns that folder, or None.

    The resumed run writes those steps again, and pruning counts only what it wrote itself."""
    folder = Path(log_dir) / "checkpoints"
    newer = [p for p in sorted(folder.glob("*_steps.*")) for pattern in FILE_PATTERNS
             if (m := pattern.match(p.name)) and int(m.group(1)) > steps]
    if not newer:
        return None
    target = numbered_folder(folder, "set_aside_")
    for path in newer:
        os.replace(path, target / path.name)
    return target


# -- pruning, logs, resume state ------------------------------------------------------------------
def check_keep_buffers(keep: int) -> None:
    if keep < 0:
        raise ValueError(f"keep_buffers must be >= 0 (0 keeps all), got {keep}")


def prune_replay_buffers(checkpoint_dir: str | os.PathLike, keep: int) -> list[Path]:
    """Delete all but the newest ``keep`` checkpointed replay buffers (``keep`` 0 deletes none); returns the deleted.

    Called after a checkpoint is complete, so the buffer it replaces is removed only then."""
    check_keep_buffers(keep)
    found = sorted((int(m.group(1)), p) for p in Path(checkpoint_dir).glob("model_replay_buffer_*_steps.pkl")
                   if (m := BUFFER_PATTERN.match(p.name)))
    doomed = [path for _, path in found[:-keep]] if keep else []
    for path in doomed:
        path.unlink()
    return doomed


def truncate_lines(path: str, keep: int) -> None:
    """Cut a text file back to its first ``keep`` whole lines (``monitor.csv`` back to a checkpoint),
    replacing it atomically; a last line without its newline (a crash mid-write) is dropped too."""
    if not os.path.exists(path):
        return
    with open(path, encoding="utf-8", newline="") as handle:
        lines = handle.readlines()
    kept = [line for line in lines[:keep] if line.endswith("\n")]
    if kept != lines:
        write_text_atomically(path, "".join(kept))


def count_lines(path: str) -> int:
    """Lines in a text file (0 where it does not exist)."""
    if not os.path.exists(path):
        return 0
    with open(path, encoding="utf-8") as handle:
        return sum(1 for _ in handle)


def read_state(checkpoint: Path, steps: int) -> ResumeState | None:
    """The resume state saved with a checkpoint, or None for a checkpoint made before they existed."""
    path = state_path(checkpoint, steps)
    if not path.exists():
        return None
    try:
        with open(path, "rb") as handle:
            state = pickle.load(handle)
    except Exception as error:
        raise CheckpointError(f"resume state {str(path)!r} could not be read: {type(error).__name__}: {error}") from None
    if not isinstance(state, ResumeState) or state.version != STATE_VERSION or state.steps != steps:
        raise CheckpointError(f"resume state {str(path)!r} is not a version-{STATE_VERSION} ResumeState of step {steps}")
    return state
