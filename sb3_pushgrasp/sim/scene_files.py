"""The scene-file format (one object per line) and the shipped challenging suite."""

from __future__ import annotations

import math
import os
from dataclasses import replace

import numpy as np

from sb3_pushgrasp.sim.catalogue import PALETTE, check_object_name, is_object_file
from sb3_pushgrasp.sim.scene_spec import ObjectSpec, SceneSpec

__all__ = ["CHALLENGING_DIR", "SCENE_FILE_HELP", "SCENE_JITTER", "challenging_suite", "jitter_scene", "read_scene_file",
           "write_scene_file"]

CHALLENGING_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes", "challenging")
SCENE_JITTER = 0.003  # metres: repeats of a scene file shift each object by up to this in x and y


def challenging_suite() -> list[str]:
    """Paths of the shipped challenging arrangements (``scenes/challenging/*.txt``), sorted by name."""
    names = sorted(n for n in os.listdir(CHALLENGING_DIR) if n.endswith(".txt"))
    return [os.path.join(CHALLENGING_DIR, name) for name in names]


def jitter_scene(spec: SceneSpec, rng: np.random.Generator, amount: float = SCENE_JITTER) -> SceneSpec:
    """The same scene with each object shifted by a uniform offset in ``[-amount, amount]`` metres
    in x and in y (neighbours that meet are pushed apart by the physics as the scene is built)."""
    shifts = rng.uniform(-amount, amount, size=(len(spec.objects), 2))
    objects = tuple(replace(o, x=o.x + float(dx), y=o.y + float(dy)) for o, (dx, dy) in zip(spec.objects, shifts, strict=True))
    return SceneSpec(objects, spec.scenario)


SCENE_FILE_HELP = "each line: SHAPE X Y Z|drop YAW_DEG [R G B] (metres, degrees, colour in [0, 1]); '#' starts a comment"


def _parse_scene_line(line: str, number: int, path: str, folder: str) -> ObjectSpec:
    fields = line.split()
    where = f"scene file {path!r} line {number}"
    if len(fields) not in (5, 8):
        raise ValueError(f"{where}: expected 5 or 8 fields, got {len(fields)} in {line!r}; {SCENE_FILE_HELP}")
    shape = fields[0]
    if is_object_file(shape) and not os.path.isabs(shape):
        shape = os.path.join(folder, shape)
    try:
        check_object_name(shape)
        x, y = float(fields[1]), float(fields[2])
        z = None if fields[3].lower() == "drop" else float(fields[3])
        yaw = math.radians(float(fields[4]))
        rgb = tuple(float(v) for v in fields[5:8]) if len(fields) == 8 else PALETTE[(number - 1) % len(PALETTE)][:3]
    except ValueError as error:
        raise ValueError(f"{where}: {error}; {SCENE_FILE_HELP}") from None
    values = [x, y, yaw, *rgb] + ([] if z is None else [z])
    if not all(math.isfinite(v) for v in values) or not all(0.0 <= c <= 1.0 for c in rgb):
        raise ValueError(f"{where}: numbers must be finite and colours in [0, 1], got {line!r}")
    return ObjectSpec(shape, x, y, z, yaw, (*rgb, 1.0), line=number)  # type: ignore[arg-type]


def read_scene_file(path: str) -> SceneSpec:
    """Read a scene file: one object per line (see ``SCENE_FILE_HELP``)."""
    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"scene file {path!r} could not be read: {error}") from None
    folder = os.path.dirname(os.path.abspath(path))
    objects = []
    for number, raw in enumerate(lines, start=1):
        line = raw.split("#", 1)[0].strip()
        if line:
            objects.append(_parse_scene_line(line, number, path, folder))
    if not objects:
        raise ValueError(f"scene file {path!r} holds no objects; {SCENE_FILE_HELP}")
    return SceneSpec(tuple(objects), path)


def write_scene_file(spec: SceneSpec, path: str) -> None:
    """Write ``spec`` in the scene-file format (dropped objects keep ``drop``)."""
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(f"# {SCENE_FILE_HELP}\n")
        for o in spec.objects:
            z = "drop" if o.z is None else f"{o.z:.4f}"
            r, g, b = o.color[:3]
            handle.write(f"{o.shape} {o.x:.4f} {o.y:.4f} {z} {math.degrees(o.yaw):.2f} {r:.3f} {g:.3f} {b:.3f}\n")
