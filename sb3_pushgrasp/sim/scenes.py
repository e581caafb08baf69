"""Scenes in one import: the specs (:mod:`.scene_spec`), the family registry and its generators
(:mod:`.scene_families`, :mod:`.scene_generators`, :mod:`.packed_scenes`, :mod:`.slot_scenes`), the file
format and the shipped suites (:mod:`.scene_files`, :mod:`.slot_scenes`), and building a spec in a simulator (:mod:`.placement`).

A generator takes a seeded ``numpy.random.Generator`` and returns a :class:`SceneSpec`, plain
data; :func:`place_scene` puts it into a :class:`~sb3_pushgrasp.sim.simulator.Simulator`, settles
it and discards what left the workspace. The same seed gives the same scene.
"""

from sb3_pushgrasp.sim.packed_scenes import PACKED_GAP, PACKED_GROUPS, packed_scene
from sb3_pushgrasp.sim.placement import build_scene, place_scene, placement_problem, remove_objects_outside
from sb3_pushgrasp.sim.scene_families import (
    CHALLENGING,
    SCENARIOS,
    SLOT,
    SCENE_FAMILIES,
    SceneFamily,
    generate_scene,
    parse_mix,
    register_scene_family,
    scenario_help,
    scene_family,
)
from sb3_pushgrasp.sim.scene_files import (
    CHALLENGING_DIR,
    SCENE_FILE_HELP,
    SCENE_JITTER,
    challenging_suite,
    jitter_scene,
    read_scene_file,
    write_scene_file,
)
from sb3_pushgrasp.sim.scene_generators import (
    covering_scene,
    gathering_scene,
    mix_scene,
    random_scene,
    scattered_scene,
)
from sb3_pushgrasp.sim.scene_spec import DroppedObject, ObjectSpec, SceneBuild, SceneSpec, WallSpec
from sb3_pushgrasp.sim.slot_scenes import SLOT_DIR, slot_scene, slot_suite

__all__ = [
    "CHALLENGING",
    "CHALLENGING_DIR",
    "PACKED_GAP",
    "PACKED_GROUPS",
    "SCENARIOS",
    "SCENE_FAMILIES",
    "SCENE_FILE_HELP",
    "SCENE_JITTER",
    "SLOT",
    "SLOT_DIR",
    "DroppedObject",
    "ObjectSpec",
    "SceneBuild",
    "SceneFamily",
    "SceneSpec",
    "WallSpec",
    "build_scene",
    "challenging_suite",
    "covering_scene",
    "gathering_scene",
    "generate_scene",
    "jitter_scene",
    "mix_scene",
    "packed_scene",
    "parse_mix",
    "place_scene",
    "placement_problem",
    "random_scene",
    "read_scene_file",
    "register_scene_family",
    "remove_objects_outside",
    "scattered_scene",
    "scenario_help",
    "scene_family",
    "slot_scene",
    "slot_suite",
    "write_scene_file",
]
