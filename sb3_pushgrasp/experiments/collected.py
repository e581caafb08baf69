"""Reading a results folder laid out as the sweep and ``collect.py`` leave it:
``<folder>/<env id>/seed_<s>/`` with ``model.zip``, ``run.json``, ``actions.csv`` and one
``evaluation_<family>.json`` per evaluated scene family (docs/design.md §9, run folders)."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

__all__ = ["evaluated_runs", "evaluations", "run_seed", "seed_folders"]

SEED_PREFIX = "seed_"


def run_seed(run_dir: str | Path) -> int:
    """The training seed a run folder is named for: ``seed_3`` → 3 (whatever seed its evaluations
    were played with)."""
    name = Path(run_dir).name
    suffix = name.removeprefix(SEED_PREFIX)
    if suffix == name or not suffix.isdigit():
        raise ValueError(f"run folder {str(run_dir)!r} is not named {SEED_PREFIX}<integer>")
    return int(suffix)


def seed_folders(folder: str | Path, env_id: str, holding: str | None = None) -> list[Path]:
    """The ``seed_<s>`` folders of ``env_id`` under ``folder`` in seed order; with ``holding``, only
    those that hold a file of that name (``"actions.csv"``: the trained ones)."""
    found = [path for path in (Path(folder) / env_id).glob(f"{SEED_PREFIX}*")
             if path.is_dir() and path.name.removeprefix(SEED_PREFIX).isdigit()]
    if holding is not None:
        found = [path for path in found if (path / holding).is_file()]
    return sorted(found, key=run_seed)


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ValueError(f"cannot read the evaluation file {str(path)!r}: {error}") from error


def evaluations(folder: str | Path, env_id: str, family: str) -> dict[int, dict[str, Any]]:
    """``{seed: evaluation summary}`` of every run of ``env_id`` evaluated on ``family``."""
    return {run_seed(run): _read_json(run / f"evaluation_{family}.json")
            for run in seed_folders(folder, env_id, holding=f"evaluation_{family}.json")}


def evaluated_runs(folder: str | Path, env_id: str, families: Iterable[str]) -> dict[int, dict[str, dict[str, Any]]]:
    """``{seed: {family: evaluation summary}}`` of the runs of ``env_id`` evaluated on every one of
    ``families`` (a run missing one is left out)."""
    families = tuple(families)
    runs = {}
    for run in seed_folders(folder, env_id):
        files = {family: run / f"evaluation_{family}.json" for family in families}
        if all(path.is_file() for path in files.values()):
            runs[run_seed(run)] = {family: _read_json(path) for family, path in files.items()}
    return runs
