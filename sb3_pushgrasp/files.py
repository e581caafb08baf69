"""Files that are whole or absent: written under a temporary name, flushed to disk, renamed into place.

A crash (kill -9, a power cut, a full disk) while one of these is written leaves the earlier file
as it was and, at worst, a ``.partial`` file beside it that nothing reads. The rename is atomic on
POSIX file systems; the folder is flushed after it, so the new name survives a power cut too.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import json
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

__all__ = ["PARTIAL_SUFFIX", "SafeModelFiles", "file_digest", "fsync_file", "fsync_folder", "numbered_folder",
           "partial_path", "publish",
           "read_json_object", "remove_partial_files", "write_atomically", "write_bytes_atomically", "write_text_atomically"]

PARTIAL_SUFFIX = ".partial"
_DIGEST_CHUNK = 1 << 20  # bytes read at a time when hashing


def partial_path(path: str | os.PathLike) -> Path:
    """Where ``path`` is written before it is renamed into place: ``<name>.partial`` beside it."""
    path = Path(path)
    return path.with_name(path.name + PARTIAL_SUFFIX)


def fsync_file(path: str | os.PathLike) -> None:
    """Flush a file's written data to disk (whoever wrote it: ``fsync`` acts on the file, not the handle)."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def fsync_folder(folder: str | os.PathLike) -> None:
    """Flush a folder's entries to disk, so a rename inside it survives a power cut."""
    with contextlib.suppress(OSError):  # some file systems cannot open or sync a folder; the rename still stands
        fsync_file(folder)


def write_atomically(path: str | os.PathLike, write: Callable[[IO[bytes]], None], publish_now: bool = True) -> Path:
    """``write(handle)`` into ``<path>.partial``, flushed to disk, then (``publish_now``) renamed to ``path``.

    Returns the path that now holds the bytes: ``path``, or the partial file for the caller to
    :func:`publish` later (a checkpoint publishes its files together, after all are written).
    On any error the partial file is removed and ``path`` is untouched."""
    path, temporary = Path(path), partial_path(path)
    try:
        with open(temporary, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise
    if publish_now:
        publish(temporary, path)
        return path
    return temporary


def write_bytes_atomically(path: str | os.PathLike, data: bytes) -> Path:
    """:func:`write_atomically` for bytes already in memory."""
    return write_atomically(path, lambda handle: handle.write(data))


def write_text_atomically(path: str | os.PathLike, text: str) -> Path:
    """:func:`write_atomically` for UTF-8 text (``newline=""``: the text's own line ends are kept)."""
    return write_bytes_atomically(path, text.encode("utf-8"))


def publish(temporary: str | os.PathLike, path: str | os.PathLike) -> None:
    """Rename a flushed ``temporary`` onto ``path`` in one step and flush the folder."""
    os.replace(temporary, path)
    fsync_folder(Path(path).parent)


def file_digest(path: str | os.PathLike) -> tuple[int, str]:
    """``(size in bytes, SHA-256 hex digest)`` of a file."""
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as handle:
        while chunk := handle.read(_DIGEST_CHUNK):
            digest.update(chunk)
            size += len(chunk)
    return size, digest.hexdigest()


def read_json_object(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON object in ``path``; ``ValueError`` naming the file where it is unreadable or not an object."""
    try:
        with open(path, encoding="utf-8") as handle:
            record = json.load(handle)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{str(path)!r} could not be read as JSON ({type(error).__name__}: {error})") from None
    if not isinstance(record, dict):
        raise ValueError(f"{str(path)!r} holds a JSON {type(record).__name__}, not an object")
    return record


def numbered_folder(parent: str | os.PathLike, prefix: str) -> Path:
    """A new, empty ``<parent>/<prefix><k>`` with the first free ``k`` (0, 1, ...)."""
    k = 0
    while os.path.exists(os.path.join(parent, f"{prefix}{k}")):
        k += 1
    folder = Path(parent) / f"{prefix}{k}"
    folder.mkdir(parents=True)
    return folder


def remove_partial_files(folder: str | os.PathLike) -> list[Path]:
    """Delete the ``*.partial`` files a crash left in ``folder``; returns them."""
    found = sorted(Path(folder).glob(f"*{PARTIAL_SUFFIX}")) if os.path.isdir(folder) else []
    for path in found:
        path.unlink()
    return found


def _save_to(path: Any, suffix: str, save: Callable[[Any], None]) -> None:
    """``save(path)`` for an open file; for a path (``suffix`` added where it has none, as SB3 does),
    ``save(handle)`` through :func:`write_atomically`."""
    if not isinstance(path, (str, os.PathLike)):
        save(path)
        return
    target = Path(path) if Path(path).suffix else Path(f"{path}{suffix}")
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(target, save)


class SafeModelFiles:
    """A mixin for an SB3 algorithm (``class PushGraspDQN(SafeModelFiles, DQN)``): ``save`` and
    ``save_replay_buffer`` to a path write atomically (:func:`write_atomically`: a crash mid-write
    keeps the earlier file), and ``load`` / ``load_replay_buffer`` of a missing, cut-short or
    foreign file raise ``ValueError`` naming the file.

    Loading unpickles code (SB3's caution): load only your own or trusted files."""

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """SB3's ``save``; a path gets ``.zip`` where it has no suffix, as SB3 names it."""
        _save_to(path, ".zip", lambda target: super(SafeModelFiles, self).save(target, exclude, include))  # type: ignore[misc]

    def save_replay_buffer(self, path: Any) -> None:
        """SB3's ``save_replay_buffer``; a path gets ``.pkl`` where it has no suffix, so SB3's and
        RL-Zoo's ``CheckpointCallback`` never leave half a buffer."""
        _save_to(path, ".pkl", lambda target: super(SafeModelFiles, self).save_replay_buffer(target))  # type: ignore[misc]

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """SB3's ``load_replay_buffer``; a damaged pickle, or a buffer of other spaces, is a ``ValueError`` naming it."""
        try:
            super().load_replay_buffer(path, truncate_last_traj)  # type: ignore[misc]
        except Exception as error:
            raise ValueError(f"replay buffer {str(path)!r} could not be loaded: {type(error).__name__}: {error}") from error
        buffer = self.replay_buffer  # type: ignore[attr-defined]
        fits = (getattr(buffer, "observation_space", None) == self.observation_space  # type: ignore[attr-defined]
                and getattr(buffer, "action_space", None) == self.action_space)  # type: ignore[attr-defined]
        if not fits:
            raise ValueError(f"replay buffer {str(path)!r} holds other observations or actions than the model: "
                             f"{getattr(buffer, 'observation_space', None)}, {getattr(buffer, 'action_space', None)}")

    @classmethod
    def load(cls, path: Any, *args: Any, **kwargs: Any) -> Any:
        """SB3's ``load``; any failure to read the file is a ``ValueError`` that names it."""
        if isinstance(path, (str, os.PathLike)) and not os.path.isfile(path) and not os.path.isfile(f"{path}.zip"):
            raise ValueError(f"model file {str(path)!r} does not exist")
        try:
            return super().load(path, *args, **kwargs)  # type: ignore[misc]
        except Exception as error:
            raise ValueError(f"model file {str(path)!r} could not be loaded as a {cls.__name__}: "
                             f"{type(error).__name__}: {error}") from error
