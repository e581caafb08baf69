"""Copy the small files of every run in a sweep folder into this folder, model paths made relative.

    .venv/bin/python docs/results/new_physics/collect.py [runs/sweep] [docs/results/new_physics]

For each finished ``<env id>/seed_<s>`` run folder (one holding its final ``model.zip``):
``actions.csv``, ``monitor.csv``, ``run.json`` and each ``evaluation_<family>.json`` (every path in
it, the model's and the scene files', written relative to the repository). Models and checkpoints
stay behind (not in git). Prints what it copied.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parents[3]
SMALL_FILES = ("actions.csv", "monitor.csv", "run.json")


def relative_paths(value):
    """``value`` (parsed JSON) with every string path inside the repository made relative to it."""
    if isinstance(value, dict):
        return {key: relative_paths(item) for key, item in value.items()}
    if isinstance(value, list):
        return [relative_paths(item) for item in value]
    if isinstance(value, str) and value.startswith(f"{REPOSITORY}{os.sep}"):
        return value[len(str(REPOSITORY)) + 1:]
    return value


def collect(source: Path, destination: Path) -> list[str]:
    copied = []
    for run in sorted(path.parent for path in source.glob("*/seed_*/model.zip")):
        target = destination / run.relative_to(source)
        target.mkdir(parents=True, exist_ok=True)
        for name in SMALL_FILES:
            if (run / name).is_file():
                shutil.copyfile(run / name, target / name)
                copied.append(str(target / name))
        for evaluation in sorted(run.glob("evaluation_*.json")):
            record = relative_paths(json.loads(evaluation.read_text(encoding="utf-8")))
            (target / evaluation.name).write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
            copied.append(str(target / evaluation.name))
    return copied


if __name__ == "__main__":
    source = Path(sys.argv[1] if len(sys.argv) > 1 else REPOSITORY / "runs" / "sweep")
    destination = Path(sys.argv[2] if len(sys.argv) > 2 else Path(__file__).resolve().parent)
    for path in collect(source, destination):
        print(os.path.relpath(path, REPOSITORY))
