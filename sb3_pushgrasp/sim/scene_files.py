"""The scene-file format (one object per line) and the shipped challenging suite."""

from __future__ import annotations

import math
import os
from dataclasses import replace

import numpy as np

from sb3_pushgrasp.sim.catalogue import PALETTE, check_object_name, is_object_file
from sb3_pushgrasp.sim.scene_spec import WALL_COLOR, ObjectSpec, SceneSpec, WallSpec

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
    in x and in y (neighbours that meet are pushed apart by the physics as the scene is built).
    Walls stay; in a scene with walls each object shifts only along its nearest wall, so that what
    the walls press stays pressed and never overlaps them."""
    shifts = rng.uniform(-amount, amount, size=(len(spec.objects), 2))
    objects = []
    for o, (dx, dy) in zip(spec.objects, shifts, strict=True):
        if spec.walls:
            wall = min(spec.walls, key=lambda w: math.hypot(w.x - o.x, w.y - o.y))
            dx, dy = dx * math.cos(wall.yaw), dx * math.sin(wall.yaw)
        objects.append(replace(o, x=o.x + float(dx), y=o.y + float(dy)))
    return replace(spec, objects=tuple(objects))


SCENE_FILE_HELP = ("each line: SHAPE X Y Z|drop YAW_DEG [R G B], or a fixed wall: wall X Y YAW_DEG LENGTH THICKNESS "
                   "HEIGHT [R G B] (metres, degrees, colour in [0, 1]); '#' starts a comment")


def _check_numbers(values: list[float], rgb: tuple[float, ...] | list[float], where: str, line: str) -> None:
    if not all(math.isfinite(v) for v in values) or not all(0.0 <= c <= 1.0 for c in rgb):
        raise ValueError(f"{where}: numbers must be finite and colours in [0, 1], got {line!r}")


def _parse_wall_line(line: str, number: int, path: str) -> WallSpec:
    fields = line.split()[1:]
    where = f"scene file {path!r} line {number}"
    if len(fields) not in (6, 9):
        raise ValueError(f"{where}: a wall needs 6 or 9 fields after 'wall', got {len(fields)} in {line!r}; "
                         f"{SCENE_FILE_HELP}")
    try:
        values = [float(v) for v in fields]
    except ValueError as error:
        raise ValueError(f"{where}: {error}; {SCENE_FILE_HELP}") from None
    x, y, yaw, length, thickness, height, *rgb = values
    _check_numbers(values, rgb, where, line)
    color = (*rgb, 1.0) if rgb else WALL_COLOR
    return WallSpec(x, y, math.radians(yaw), length, thickness, height, color, line=number)  # type: ignore[arg-type]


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
    _check_numbers([x, y, yaw, *rgb] + ([] if z is None else [z]), rgb, where, line)
    return ObjectSpec(shape, x, y, z, yaw, (*rgb, 1.0), line=number)  # type: ignore[arg-type]


def read_scene_file(path: str) -> SceneSpec:
    """Read a scene file: one object per line (see ``SCENE_FILE_HELP``)."""
    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"scene file {path!r} could not be read: {error}") from None
    folder = os.path.dirname(os.path.abspath(path))
    objects, walls = [], []
    for number, raw in enumerate(lines, start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.split(maxsplit=1)[0] == "wall":
            walls.append(_parse_wall_line(line, number, path))
        else:
            objects.append(_parse_scene_line(line, number, path, folder))
    if not objects:
        raise ValueError(f"scene file {path!r} holds no objects; {SCENE_FILE_HELP}")
    return SceneSpec(tuple(objects), path, tuple(walls))


def write_scene_file(spec: SceneSpec, path: str, comment: str = "") -> None:
    """Write ``spec`` in the scene-file format (dropped objects keep ``drop``; walls first), with
    ``comment`` lines on top."""
    with open(path, "w", encoding="utf-8") as handle:
        for text in comment.splitlines():
            handle.write(f"# {text}\n")
        handle.write(f"# {SCENE_FILE_HELP}\n")
        for w in spec.walls:
            r, g, b = w.color[:3]
            handle.write(f"wall {w.x:.4f} {w.y:.4f} {math.degrees(w.yaw):.2f} {w.length:.4f} {w.thickness:.4f} "
                         f"{w.height:.4f} {r:.3f} {g:.3f} {b:.3f}\n")
        for o in spec.objects:
            z = "drop" if o.z is None else f"{o.z:.4f}"
            r, g, b = o.color[:3]
            handle.write(f"{o.shape} {o.x:.4f} {o.y:.4f} {z} {math.degrees(o.yaw):.2f} {r:.3f} {g:.3f} {b:.3f}\n")
