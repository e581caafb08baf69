"""The one registry of scene families: what ``scenario=`` accepts, for the env, the command line,
the docstrings and the evaluation (docs/design.md §10a).

A family turns a seeded ``numpy.random.Generator`` into a :class:`~sb3_pushgrasp.sim.scene_spec.SceneSpec`.
Named families live in :data:`SCENE_FAMILIES` (``register_scene_family`` adds one); three more kinds
of name are understood without registering: a blend such as ``"random:3,packed:1"``, a mix such as
``"3U+3K"`` and a scene-file path.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sb3_pushgrasp.sim.catalogue import ALL_SHAPES, resolve_object_set, shape_names
from sb3_pushgrasp.sim.layouts import pick_shapes
from sb3_pushgrasp.sim.packed_scenes import packed_scene
from sb3_pushgrasp.sim.scene_files import challenging_suite, jitter_scene, read_scene_file
from sb3_pushgrasp.sim.scene_generators import covering_scene, gathering_scene, mix_scene, random_scene
from sb3_pushgrasp.sim.scene_spec import SceneSpec
from sb3_pushgrasp.sim.slot_scenes import slot_scene, slot_suite
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, WorkspaceBounds

__all__ = [
    "CHALLENGING",
    "MAX_OBJECTS",
    "SCENARIOS",
    "SCENE_FAMILIES",
    "SLOT",
    "SceneFamily",
    "generate_scene",
    "parse_blend",
    "parse_mix",
    "register_scene_family",
    "scenario_help",
    "scene_family",
]

CHALLENGING = "challenging"  # the name of the shipped suite of hand-designed arrangements
SLOT = "slot"  # bars packed between two rails: the family that needs pushes (issue 46)
MIX_PATTERN = re.compile(r"^(\d+)U\+(\d+)K$")
BLEND_PART = re.compile(r"^([a-z_]+):(\d+(?:\.\d+)?)$")
MAX_OBJECTS = 30

#: ``(rng, num_objects, object_set, bounds) -> SceneSpec``; ``object_set`` is a resolved list of
#: shape names or object files, or None for the known shapes.
Generate = Callable[[np.random.Generator, int, "list[str] | None", WorkspaceBounds], SceneSpec]
Layout = Callable[[np.random.Generator, list[str], WorkspaceBounds], SceneSpec]


def _no_files() -> list[str]:
    return []


@dataclass(frozen=True)
class SceneFamily:
    """A kind of scene.

    :param name: what ``scenario=`` takes.
    :param summary: one line for help texts.
    :param generate: ``(rng, num_objects, object_set, bounds) -> SceneSpec``.
    :param files: the scene files an evaluation plays one by one instead of drawing (the
        challenging suite, a given file); empty for drawn families.
    """

    name: str
    summary: str
    generate: Generate
    files: Callable[[], list[str]] = field(default=_no_files)


def _check_count(num_objects: object) -> int:
    if isinstance(num_objects, bool) or not isinstance(num_objects, (int, np.integer)) or \
            not 1 <= num_objects <= MAX_OBJECTS:
        raise ValueError(f"num_objects must be an integer in [1, {MAX_OBJECTS}], got {num_objects!r}")
    return int(num_objects)


def drawn_family(name: str, summary: str, layout: Layout) -> SceneFamily:
    """A family that draws ``num_objects`` shapes from the object set and lays them out with ``layout``."""
    def generate(rng: np.random.Generator, num_objects: int, object_set: list[str] | None,
                 bounds: WorkspaceBounds) -> SceneSpec:
        count = _check_count(num_objects)
        pool = object_set if object_set is not None else shape_names(novel=False)
        return layout(rng, pick_shapes(rng, pool, count), bounds)
    return SceneFamily(name, summary, generate)


def _challenging(rng: np.random.Generator, num_objects: int, object_set: list[str] | None,
                 bounds: WorkspaceBounds) -> SceneSpec:
    suite = challenging_suite()
    return jitter_scene(read_scene_file(suite[int(rng.integers(len(suite)))]), rng)


def _slot(rng: np.random.Generator, num_objects: int, object_set: list[str] | None, bounds: WorkspaceBounds) -> SceneSpec:
    return slot_scene(rng, bounds=bounds)


SCENE_FAMILIES: dict[str, SceneFamily] = {}


def register_scene_family(family: SceneFamily) -> SceneFamily:
    """Add a named family (a new name, not a mix pattern); returns it."""
    if family.name in SCENE_FAMILIES or parse_mix(family.name) is not None:
        raise ValueError(f"scene family {family.name!r} is taken; registered: {', '.join(SCENE_FAMILIES)}")
    SCENE_FAMILIES[family.name] = family
    return family


def parse_mix(scenario: str) -> tuple[int, int] | None:
    """``"3U+3K"`` -> ``(3, 3)`` (novel, known counts); None where it is not a mix."""
    match = MIX_PATTERN.match(scenario)
    return (int(match.group(1)), int(match.group(2))) if match else None


def _mix_family(name: str, novel: int, known: int) -> SceneFamily:
    def generate(rng: np.random.Generator, num_objects: int, object_set: list[str] | None,
                 bounds: WorkspaceBounds) -> SceneSpec:
        if object_set is None:
            return mix_scene(rng, novel, known, bounds)
        novel_set = [n for n in object_set if n in ALL_SHAPES and ALL_SHAPES[n].novel]
        known_set = [n for n in object_set if n not in novel_set]
        return mix_scene(rng, novel, known, bounds, novel_set or None, known_set or None)
    return SceneFamily(name, f"{novel} novel and {known} known shapes placed apart (num_objects ignored)", generate)


def parse_blend(scenario: str) -> dict[str, float] | None:
    """``"random:3,packed:1"`` -> ``{"random": 0.75, "packed": 0.25}`` (registered families and their
    shares of the episodes); None where it is not a blend. ``ValueError`` for an unknown family."""
    parts = [BLEND_PART.match(part.strip()) for part in scenario.split(",")]
    if len(parts) < 2 or not all(parts):
        return None
    weights = {m.group(1): float(m.group(2)) for m in parts if m}
    unknown = sorted(set(weights) - set(SCENE_FAMILIES))
    if unknown or len(weights) < len(parts) or sum(weights.values()) <= 0:
        raise ValueError(f"blend {scenario!r}: each part must be a distinct registered family with a weight, not all 0; "
                         f"unknown: {unknown}; registered: {', '.join(SCENE_FAMILIES)}")
    total = sum(weights.values())
    return {name: weight / total for name, weight in weights.items()}


def _blend_family(name: str, shares: dict[str, float]) -> SceneFamily:
    families, probabilities = [SCENE_FAMILIES[n] for n in shares], list(shares.values())

    def generate(rng: np.random.Generator, num_objects: int, object_set: list[str] | None,
                 bounds: WorkspaceBounds) -> SceneSpec:
        family = families[int(rng.choice(len(families), p=probabilities))]
        return family.generate(rng, num_objects, object_set, bounds)
    summary = "each episode one of " + ", ".join(f"{n} ({share:.0%})" for n, share in shares.items())
    return SceneFamily(name, summary, generate)


def _file_family(path: str) -> SceneFamily:
    return SceneFamily(path, "the scene file, as written", lambda *_: read_scene_file(path), files=lambda: [path])


def scene_family(scenario: str) -> SceneFamily:
    """The family a ``scenario`` names: a registered name, a blend of them like ``"random:3,packed:1"``
    (a training mixture: each episode's family drawn by share), a mix like ``"3U+3K"`` or a scene file."""
    if isinstance(scenario, str):
        if scenario in SCENE_FAMILIES:
            return SCENE_FAMILIES[scenario]
        blend = parse_blend(scenario)
        if blend is not None:
            return _blend_family(scenario, blend)
        mix = parse_mix(scenario)
        if mix is not None:
            return _mix_family(scenario, *mix)
        if os.path.isfile(scenario):
            return _file_family(scenario)
    raise ValueError(f"unknown scenario {scenario!r}; allowed: {scenario_help()}")


def scenario_help() -> str:
    """``"random, gathering, covering, packed, challenging, slot, a blend like 'random:3,packed:1', a
    mix like '3U+3K', or a scene file path"``."""
    return f"{', '.join(SCENE_FAMILIES)}, a blend like 'random:3,packed:1', a mix like '3U+3K', or a scene file path"


def generate_scene(scenario: str, rng: np.random.Generator, num_objects: int = 10,
                   object_set: str | Sequence[str] | None = None,
                   bounds: WorkspaceBounds = DEFAULT_BOUNDS) -> SceneSpec:
    """A scene spec for a scenario (:func:`scene_family`); the same ``rng`` state gives the same spec.

    :param num_objects: objects per scene for the drawn families (a mix sets its own counts).
    :param object_set: shape names or object files to draw from, or one name as a string: a shape,
        a file, or a named set (``"known"``, ``"novel"``, ``"all"``); default: the known shapes.
    """
    return scene_family(scenario).generate(rng, num_objects, resolve_object_set(object_set), bounds)


for _family in (
    drawn_family("random", "objects dropped at uniform positions over the middle (VPG's training scene)", random_scene),
    drawn_family("gathering", "a tight cluster of touching objects (the paper's Fig. 1a)", gathering_scene),
    drawn_family("covering", "a cluster with some objects resting on others (the paper's Fig. 1b)", covering_scene),
    drawn_family("packed", "groups 0.5 mm apart: rows, blocks, an enclosed object, leaning pairs", packed_scene),
    SceneFamily(CHALLENGING, "a file of the shipped hand-designed suite per episode, jittered by up to 3 mm",
                _challenging, files=challenging_suite),
    SceneFamily(SLOT, "3-5 bars packed between two low rails, that only a push along the slot frees, and 0-2 loose "
                "objects (num_objects ignored); evaluations play the shipped files", _slot, files=slot_suite),
):
    register_scene_family(_family)

SCENARIOS = tuple(SCENE_FAMILIES)  # the registered names, in registration order
