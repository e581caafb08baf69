"""Scene generators and scene files: seeded specs that a simulator applies.

A generator takes a seeded ``numpy.random.Generator`` and returns a :class:`SceneSpec`, plain
data; :func:`build_scene` puts it into a :class:`~sb3_pushgrasp.sim.simulator.Simulator`, settles
it and discards what left the workspace. The same seed gives the same scene.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel
from sb3_pushgrasp.sim.objects import (
    ALL_SHAPES,
    PALETTE,
    check_object_name,
    create_object,
    is_object_file,
    resolve_object_set,
    shape_names,
)
from sb3_pushgrasp.sim.simulator import Simulator
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = [
    "CHALLENGING",
    "SCENARIOS",
    "SCENE_JITTER",
    "DroppedObject",
    "ObjectSpec",
    "SceneBuild",
    "SceneSpec",
    "build_scene",
    "challenging_suite",
    "generate_scene",
    "jitter_scene",
    "packed_scene",
    "parse_mix",
    "place_scene",
    "placement_problem",
    "read_scene_file",
    "remove_objects_outside",
    "scattered_scene",
    "write_scene_file",
]

SCENARIOS = ("random", "gathering", "covering", "packed")
MIX_PATTERN = re.compile(r"^(\d+)U\+(\d+)K$")
DROP_GAP = 0.004  # metres between a dropped object and what it lands on
PACKED_GAP = 0.0005  # metres between neighbours in a packed scene (the issue: gaps of at most 1 mm)
PACKED_GROUPS = ("row", "block", "enclosed", "leaning")
CHALLENGING = "challenging"  # the name of the shipped suite of hand-designed arrangements
CHALLENGING_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes", "challenging")
SCENE_JITTER = 0.003  # metres: repeats of a scene file shift each object by up to this in x and y
GENERIC_RADIUS = 0.035  # footprint radius assumed for objects loaded from files, metres


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a scene.

    :param shape: catalogue name or object file path.
    :param x, y: world position of the object's frame, metres.
    :param z: height of the object's lowest point above the table, metres, or ``None`` to drop it
        onto whatever lies below.
    :param yaw: rotation about world z, radians.
    :param color: RGBA in [0, 1].
    :param line: the scene-file line it came from, or None.
    """

    shape: str
    x: float
    y: float
    z: float | None
    yaw: float
    color: tuple[float, float, float, float]
    line: int | None = None

    def describe(self, index: int) -> str:
        """``"line 12 (cube)"`` for an object from a file, else ``"object 3 (cube)"``."""
        where = f"line {self.line}" if self.line is not None else f"object {index}"
        return f"{where} ({os.path.basename(self.shape)})"


@dataclass(frozen=True)
class DroppedObject:
    """An object of a spec that is not in the built scene, and why."""

    index: int
    spec: ObjectSpec
    reason: str


@dataclass(frozen=True)
class SceneBuild:
    """What :func:`place_scene` built: the names kept, and the objects dropped with the reason."""

    kept: list[str]
    dropped: list[DroppedObject]

    def summary(self, source: str) -> str:
        """One line naming every dropped object and why, e.g. for a warning."""
        parts = [f"{d.spec.describe(d.index)}: {d.reason}" for d in self.dropped]
        total = len(self.kept) + len(self.dropped)
        return f"{source}: {len(self.dropped)} of {total} objects dropped: " + "; ".join(parts)


@dataclass(frozen=True)
class SceneSpec:
    """A scene: its objects in placement order, and the scenario that made it."""

    objects: tuple[ObjectSpec, ...]
    scenario: str

    def count(self, novel: bool) -> int:
        """How many objects are catalogue shapes of the novel (True) or known (False) set."""
        return sum(1 for o in self.objects if o.shape in ALL_SHAPES and ALL_SHAPES[o.shape].novel == novel)


# -- generators ---------------------------------------------------------------------------------
def _radius(shape: str) -> float:
    return ALL_SHAPES[shape].footprint_radius if shape in ALL_SHAPES else GENERIC_RADIUS


def _colors(rng: np.random.Generator, count: int) -> list[tuple[float, float, float, float]]:
    order = rng.permutation(len(PALETTE))
    return [PALETTE[int(order[k % len(PALETTE)])] for k in range(count)]


def _pick_shapes(rng: np.random.Generator, pool: Sequence[str], count: int) -> list[str]:
    return [pool[int(k)] for k in rng.integers(0, len(pool), size=count)]


def _random_layout(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds, margin: float,
                   separate: bool) -> list[tuple[float, float]]:
    """Uniform xy positions in the bounds shrunk by ``margin``; with ``separate``, footprints avoid
    each other where 200 tries per object allow."""
    low = np.array([bounds.x[0] + margin, bounds.y[0] + margin])
    high = np.array([bounds.x[1] - margin, bounds.y[1] - margin])
    placed: list[tuple[float, float]] = []
    for shape in shapes:
        candidate = rng.uniform(low, high)
        for _ in range(200 if separate else 0):
            clear = all(math.dist(candidate, p) > _radius(shape) + _radius(shapes[j]) for j, p in enumerate(placed))
            if clear:
                break
            candidate = rng.uniform(low, high)
        placed.append((float(candidate[0]), float(candidate[1])))
    return placed


def _objects(shapes: list[str], positions: list[tuple[float, float]], z: float | None,
             rng: np.random.Generator) -> tuple[ObjectSpec, ...]:
    """Specs at the given xy with random yaws and palette colours."""
    yaws, colors = rng.uniform(0, 2 * math.pi, len(shapes)), _colors(rng, len(shapes))
    return tuple(ObjectSpec(s, x, y, z, float(a), c) for s, (x, y), a, c in zip(shapes, positions, yaws, colors, strict=True))


def random_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """Objects dropped at uniform positions over the middle of the workspace (VPG's training scene)."""
    positions = _random_layout(rng, shapes, bounds, margin=0.08, separate=False)
    return SceneSpec(_objects(shapes, positions, None, rng), "random")


def _footprint(shape: str, yaw: float) -> tuple[float, float]:
    """Full xy extents (metres) of a shape turned by a multiple of 90 degrees."""
    half = ALL_SHAPES[shape].half_extents[:2] if shape in ALL_SHAPES else np.array([GENERIC_RADIUS] * 2)
    width, depth = 2 * float(half[0]), 2 * float(half[1])
    return (depth, width) if round(yaw / (math.pi / 2)) % 2 else (width, depth)


def _shelf_pack(rng: np.random.Generator, shapes: list[str], gap: float) -> list[tuple[str, float, float, float]]:
    """Shapes side by side in rows (shelf packing) about the origin, each axis-aligned or turned by
    90 degrees: ``(shape, x, y, yaw)`` per shape, in order."""
    yaws = [float(rng.integers(0, 4)) * math.pi / 2 for _ in shapes]
    sizes = [_footprint(s, a) for s, a in zip(shapes, yaws, strict=True)]
    row_limit = 1.15 * math.sqrt(sum((w + gap) * (d + gap) for w, d in sizes))
    rows: list[list[int]] = [[]]
    widths = [0.0]
    for k, (w, _) in enumerate(sizes):
        if rows[-1] and widths[-1] + w > row_limit:
            rows.append([])
            widths.append(0.0)
        rows[-1].append(k)
        widths[-1] += w + gap
    depths = [max(sizes[k][1] for k in row) + gap for row in rows]
    placed: list[tuple[str, float, float, float]] = [("", 0.0, 0.0, 0.0)] * len(shapes)
    y = -sum(depths) / 2
    for row, row_depth, row_width in zip(rows, depths, widths, strict=True):
        x = -row_width / 2
        for k in row:
            w = sizes[k][0]
            placed[k] = (shapes[k], x + w / 2, y + row_depth / 2, yaws[k])
            x += w + gap
        y += row_depth
    return placed


def _extent(placed: list[tuple[str, float, float, float]]) -> tuple[float, float]:
    """Half extents (x, y) of a local layout's footprints about the origin, metres."""
    half_x = max(abs(x) + _footprint(s, a)[0] / 2 for s, x, _, a in placed)
    half_y = max(abs(y) + _footprint(s, a)[1] / 2 for s, _, y, a in placed)
    return half_x, half_y


def _cluster(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds, gap: float = 0.002) -> list[ObjectSpec]:
    """Objects side by side in rows (shelf packing) at a random place in the workspace."""
    placed = _shelf_pack(rng, shapes, gap)
    half_x, half_y = _extent(placed)
    centre_x = rng.uniform(bounds.x[0] + half_x + 0.02, bounds.x[1] - half_x - 0.02)
    centre_y = rng.uniform(bounds.y[0] + half_y + 0.02, bounds.y[1] - half_y - 0.02)
    colors = _colors(rng, len(shapes))
    return [ObjectSpec(shape, centre_x + x, centre_y + y, 0.0, yaw, color)
            for (shape, x, y, yaw), color in zip(placed, colors, strict=True)]


def gathering_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """A tight cluster of touching objects (the paper's Fig. 1a)."""
    return SceneSpec(tuple(_cluster(rng, shapes, bounds)), "gathering")


def covering_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """A cluster with some objects resting on top of others (the paper's Fig. 1b).

    About 60 % of the objects form the bottom layer; each of the others is dropped on top of one.
    """
    base_count = max(1, math.ceil(0.6 * len(shapes)))
    base = _cluster(rng, shapes[:base_count], bounds)
    colors = _colors(rng, len(shapes))
    top = []
    for k, shape in enumerate(shapes[base_count:]):
        under = base[int(rng.integers(0, len(base)))]
        jitter = rng.uniform(-0.008, 0.008, 2)
        top.append(ObjectSpec(shape, under.x + float(jitter[0]), under.y + float(jitter[1]), None,
                              float(rng.uniform(0, 2 * math.pi)), colors[base_count + k]))
    return SceneSpec((*base, *top), "covering")


# -- packed: the challenging arrangements of issue 10 --------------------------------------------
_Local = list[tuple[str, float, float, float, float | None]]  # shape, x, y, yaw, z (None: dropped)


def _row_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """Shapes in one line along local x, touching (gaps of PACKED_GAP)."""
    yaws = [float(rng.integers(0, 2)) * math.pi / 2 for _ in shapes]
    widths = [_footprint(s, a)[0] for s, a in zip(shapes, yaws, strict=True)]
    x = -(sum(widths) + PACKED_GAP * (len(shapes) - 1)) / 2
    local: _Local = []
    for shape, yaw, width in zip(shapes, yaws, widths, strict=True):
        local.append((shape, x + width / 2, 0.0, yaw, 0.0))
        x += width + PACKED_GAP
    return local


def _block_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """Shapes shelf-packed into a compact block (rows touching rows)."""
    return [(shape, x, y, yaw, 0.0) for shape, x, y, yaw in _shelf_pack(rng, shapes, PACKED_GAP)]


def _enclosed_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """The first shape in the middle, up to four others touching it on its four sides."""
    centre = shapes[0]
    yaw = float(rng.integers(0, 2)) * math.pi / 2
    width, depth = _footprint(centre, yaw)
    local: _Local = [(centre, 0.0, 0.0, yaw, 0.0)]
    for shape, (dx, dy) in zip(shapes[1:5], ((1, 0), (-1, 0), (0, 1), (0, -1)), strict=False):
        # Turn each neighbour so its long side lies against the middle one.
        side_yaw = 0.0 if dy else math.pi / 2
        w, d = _footprint(shape, side_yaw)
        x = dx * (width / 2 + PACKED_GAP + w / 2)
        y = dy * (depth / 2 + PACKED_GAP + d / 2)
        local.append((shape, x, y, side_yaw, 0.0))
    return local


def _leaning_group(rng: np.random.Generator, shapes: list[str]) -> _Local:
    """The second shape dropped half over the edge of the first, so that it comes to lean on it."""
    base, leaner = shapes[0], shapes[1]
    base_width = _footprint(base, 0.0)[0]
    leaner_length = _footprint(leaner, 0.0)[0]
    offset = base_width / 2 + 0.3 * leaner_length
    return [(base, 0.0, 0.0, 0.0, 0.0), (leaner, offset, 0.0, 0.0, None)]


_GROUP_BUILDERS = {"row": _row_group, "block": _block_group, "enclosed": _enclosed_group, "leaning": _leaning_group}
_GROUP_SIZES = {"row": (2, 5), "block": (4, 9), "enclosed": (3, 5), "leaning": (2, 2)}


def _group_kinds(rng: np.random.Generator, count: int) -> list[tuple[str, int]]:
    """Split ``count`` objects into packed groups, ``(kind, size)`` each. Objects too few for the
    kind drawn last join the group before as a block (a scene of one object is a row of one)."""
    groups: list[tuple[str, int]] = []
    left = count
    while left > 0:
        kind = PACKED_GROUPS[int(rng.integers(len(PACKED_GROUPS)))]
        low, high = _GROUP_SIZES[kind]
        if left < low:
            if groups:
                groups[-1] = ("block", groups[-1][1] + left)
            else:
                groups.append(("row", left))
            break
        size = int(rng.integers(low, min(high, left) + 1))
        groups.append((kind, size))
        left -= size
    return groups


def _place_groups(rng: np.random.Generator, groups: list[_Local], bounds: WorkspaceBounds) -> list[_Local]:
    """Turn each group by a random yaw and put it at a random place apart from the others."""
    placed: list[tuple[float, float, float]] = []  # centre x, y and radius of each group
    result: list[_Local] = []
    for local in groups:
        radius = max(math.hypot(x, y) + _radius(shape) for shape, x, y, _, _ in local)
        turn = float(rng.uniform(0, 2 * math.pi))
        low = np.array([bounds.x[0], bounds.y[0]]) + radius + 0.01
        high = np.array([bounds.x[1], bounds.y[1]]) - radius - 0.01
        centre = rng.uniform(low, np.maximum(high, low))
        for _ in range(200):
            if all(math.dist(centre, (cx, cy)) > radius + r + 0.01 for cx, cy, r in placed):
                break
            centre = rng.uniform(low, np.maximum(high, low))
        placed.append((float(centre[0]), float(centre[1]), radius))
        cos, sin = math.cos(turn), math.sin(turn)
        result.append([(shape, float(centre[0] + cos * x - sin * y), float(centre[1] + sin * x + cos * y),
                        (yaw + turn) % (2 * math.pi), z) for shape, x, y, yaw, z in local])
    return result


def packed_scene(rng: np.random.Generator, shapes: list[str], bounds: WorkspaceBounds) -> SceneSpec:
    """Objects in contact (gaps of 0.5 mm): rows, compact blocks, an object enclosed by others on
    its four sides, and leaning pairs; each group turned by a random yaw and placed apart from the
    others. A grasp into one of these must first make room, by a push."""
    groups: list[_Local] = []
    start = 0
    for kind, size in _group_kinds(rng, len(shapes)):
        groups.append(_GROUP_BUILDERS[kind](rng, shapes[start:start + size]))
        start += size
    colors = iter(_colors(rng, len(shapes)))
    return SceneSpec(tuple(ObjectSpec(shape, x, y, z, yaw, next(colors))
                           for group in _place_groups(rng, groups, bounds) for shape, x, y, yaw, z in group), "packed")


def parse_mix(scenario: str) -> tuple[int, int] | None:
    """``"3U+3K"`` -> ``(3, 3)`` (novel, known counts); None where it is not a mix."""
    match = MIX_PATTERN.match(scenario)
    return (int(match.group(1)), int(match.group(2))) if match else None


def mix_scene(rng: np.random.Generator, novel: int, known: int, bounds: WorkspaceBounds,
              novel_set: Sequence[str] | None = None, known_set: Sequence[str] | None = None) -> SceneSpec:
    """``novel`` novel and ``known`` known shapes, placed apart at random (the paper's Table I)."""
    shapes = _pick_shapes(rng, list(novel_set or shape_names(novel=True)), novel)
    shapes += _pick_shapes(rng, list(known_set or shape_names(novel=False)), known)
    return scattered_scene(rng, shapes, bounds, f"{novel}U+{known}K")


def scattered_scene(rng: np.random.Generator, shapes: Sequence[str], bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                    scenario: str = "scattered") -> SceneSpec:
    """Exactly these shapes, in random order, placed apart at random positions and yaws."""
    for name in shapes:
        check_object_name(name)
    ordered = [shapes[int(k)] for k in rng.permutation(len(shapes))]
    positions = _random_layout(rng, ordered, bounds, margin=0.06, separate=True)
    return SceneSpec(_objects(ordered, positions, 0.0, rng), scenario)


def generate_scene(
    scenario: str,
    rng: np.random.Generator,
    num_objects: int = 10,
    object_set: str | Sequence[str] | None = None,
    bounds: WorkspaceBounds = DEFAULT_BOUNDS,
) -> SceneSpec:
    """A scene spec for a scenario.

    :param scenario: ``"random"``, ``"gathering"``, ``"covering"``, ``"packed"``, a mix such as ``"3U+3K"``
        (novel + known catalogue shapes; ``num_objects`` is ignored), ``"challenging"`` (a file of
        the shipped suite drawn by ``rng``, jittered by :data:`SCENE_JITTER`) or a scene file path.
    :param rng: seeded generator; the same state gives the same spec.
    :param num_objects: objects per scene for the generated scenarios.
    :param object_set: shape names or object files to draw from, or one name as a string: a shape,
        a file, or a named set (``"known"``, ``"novel"``, ``"all"``); default: the known shapes.
    """
    object_set = resolve_object_set(object_set)
    pool = object_set if object_set is not None else shape_names(novel=False)
    mix = parse_mix(scenario) if isinstance(scenario, str) else None
    if mix is not None:
        if object_set is None:
            return mix_scene(rng, mix[0], mix[1], bounds)
        novel = [n for n in pool if n in ALL_SHAPES and ALL_SHAPES[n].novel]
        known = [n for n in pool if n not in novel]
        return mix_scene(rng, mix[0], mix[1], bounds, novel or None, known or None)
    if isinstance(scenario, str) and scenario in SCENARIOS:
        if isinstance(num_objects, bool) or not isinstance(num_objects, (int, np.integer)) or not 1 <= num_objects <= 30:
            raise ValueError(f"num_objects must be an integer in [1, 30], got {num_objects!r}")
        shapes = _pick_shapes(rng, pool, int(num_objects))
        generator = {"random": random_scene, "gathering": gathering_scene, "covering": covering_scene,
                     "packed": packed_scene}[scenario]
        return generator(rng, shapes, bounds)
    if scenario == CHALLENGING:
        suite = challenging_suite()
        return jitter_scene(read_scene_file(suite[int(rng.integers(len(suite)))]), rng)
    if isinstance(scenario, str) and os.path.isfile(scenario):
        return read_scene_file(scenario)
    raise ValueError(
        f"unknown scenario {scenario!r}; allowed: {', '.join(SCENARIOS)}, a mix like '3U+3K', '{CHALLENGING}', "
        "or a scene file path"
    )


# -- scene files --------------------------------------------------------------------------------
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


# -- applying a spec ----------------------------------------------------------------------------
def _support_height(sim: Simulator, low: np.ndarray, high: np.ndarray, ignore: int) -> float:
    """Highest surface below the xy box ``[low, high]`` (ray casts on a 4 x 4 grid), metres."""
    xs, ys = np.linspace(low[0], high[0], 4), np.linspace(low[1], high[1], 4)
    starts = [(x, y, 1.0) for x in xs for y in ys]
    ends = [(x, y, -0.1) for x in xs for y in ys]
    top = 0.0
    for hit in sim.client.rayTestBatch(starts, ends):
        if hit[0] >= 0 and hit[0] != ignore:
            top = max(top, hit[3][2])
    return top


def _place(sim: Simulator, spec: ObjectSpec, name: str, contact: ContactModel) -> None:
    orientation = np.array(sim.client.getQuaternionFromEuler([0.0, 0.0, spec.yaw]))
    body = create_object(sim.client, spec.shape, np.array([spec.x, spec.y, 0.6]), orientation, spec.color, contact)
    sim.add_body(name, body, is_object=True)
    low, high = sim.aabb(name)
    bottom = (_support_height(sim, low, high, body) + DROP_GAP) if spec.z is None else spec.z + 0.0005
    # Keep the base's xy: a multi-part shape's base is its first part, off the shape frame at (x, y).
    position, _ = sim.pose(name)
    sim.client.resetBasePositionAndOrientation(body, [position[0], position[1], position[2] - low[2] + bottom], orientation)


def _object_name(index: int, shape: str) -> str:
    stem = os.path.splitext(os.path.basename(shape))[0] if is_object_file(shape) else shape
    return f"{index:02d}_{stem}"


def remove_objects_outside(sim: Simulator, bounds: WorkspaceBounds) -> list[str]:
    """Remove the objects whose centre left the workspace (xy) or fell below the table; their names."""
    gone = []
    for name in sim.object_names:
        position, _ = sim.pose(name)
        if not bounds.contains(position[0], position[1]) or position[2] < bounds.z[0] - 0.05:
            sim.remove_body(name)
            gone.append(name)
    return gone


def placement_problem(spec: ObjectSpec, bounds: WorkspaceBounds) -> str | None:
    """Why an object cannot be placed where its spec says (outside the workspace in xy, below the
    table, above the workspace's top), or None where it can."""
    if not bounds.contains(spec.x, spec.y):
        return (f"({spec.x:.3f}, {spec.y:.3f}) is outside the workspace x in [{bounds.x[0]:.3f}, {bounds.x[1]:.3f}], "
                f"y in [{bounds.y[0]:.3f}, {bounds.y[1]:.3f}] m")
    if spec.z is not None and spec.z < bounds.z[0]:
        return f"z {spec.z:.3f} m is below the table top ({bounds.z[0]:.3f} m)"
    if spec.z is not None and spec.z > bounds.z[1]:
        return f"z {spec.z:.3f} m is above the workspace's top ({bounds.z[1]:.3f} m)"
    return None


def place_scene(sim: Simulator, spec: SceneSpec, bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                steps_per_object: int = 120, settle_steps: int = 600,
                contact: ContactModel = DEFAULT_CONTACT) -> SceneBuild:
    """Add a scene's objects one by one, settle, and discard what left the workspace.

    Objects that cannot be placed (:func:`placement_problem`) are skipped; objects that fell out
    of the workspace while the scene settled are removed. Both are reported with the reason.

    :param steps_per_object: physics budget for each object to land before the next comes.
    :param settle_steps: physics budget for the final settling.
    :param contact: density and friction of the objects.
    """
    dropped, placed = [], {}
    for index, obj in enumerate(spec.objects):
        problem = placement_problem(obj, bounds)
        if problem is not None:
            dropped.append(DroppedObject(index, obj, problem))
            continue
        name = _object_name(index, obj.shape)
        _place(sim, obj, name, contact)
        placed[name] = index
        sim.settle(max_steps=steps_per_object)
    sim.settle(max_steps=settle_steps)
    for name in remove_objects_outside(sim, bounds):
        index = placed[name]
        dropped.append(DroppedObject(index, spec.objects[index], "left the workspace while the scene settled"))
    dropped.sort(key=lambda d: d.index)
    return SceneBuild(sim.object_names, dropped)


def build_scene(sim: Simulator, spec: SceneSpec, bounds: WorkspaceBounds = DEFAULT_BOUNDS,
                steps_per_object: int = 120, settle_steps: int = 600,
                contact: ContactModel = DEFAULT_CONTACT) -> list[str]:
    """:func:`place_scene`, returning the names of the objects left in the workspace."""
    return place_scene(sim, spec, bounds, steps_per_object, settle_steps, contact).kept
