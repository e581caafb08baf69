"""Scene specs, mixes, scene files, the shape catalogue and their bad input (no physics needed)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_pushgrasp.sim.cameras import CameraConfig, make_rig
from sb3_pushgrasp.sim.objects import KNOWN_SHAPES, NOVEL_SHAPES, create_object
from sb3_pushgrasp.sim.scenes import build_scene, generate_scene, read_scene_file, write_scene_file
from sb3_pushgrasp.sim.simulator import Simulator


def test_catalogue_sizes_fit_the_hand():
    assert len(KNOWN_SHAPES) >= 6
    assert set(NOVEL_SHAPES) == {"triangle", "semicircle", "cylinder"}
    for spec in (*KNOWN_SHAPES.values(), *NOVEL_SHAPES.values()):
        narrowest = 2 * min(spec.half_extents[:2])
        assert narrowest <= 0.07, spec.name
        assert not spec.novel or spec.name in NOVEL_SHAPES


@pytest.mark.parametrize("scenario", ["random", "gathering", "covering", "2U+4K"])
def test_same_seed_same_spec(scenario):
    first = generate_scene(scenario, np.random.default_rng(7), num_objects=10)
    second = generate_scene(scenario, np.random.default_rng(7), num_objects=10)
    other = generate_scene(scenario, np.random.default_rng(8), num_objects=10)
    assert first == second and first != other


@pytest.mark.parametrize(("mix", "novel", "known"), [("1U+5K", 1, 5), ("3U+3K", 3, 3), ("5U+1K", 5, 1)])
def test_mix_counts(mix, novel, known):
    spec = generate_scene(mix, np.random.default_rng(0))
    assert spec.count(novel=True) == novel and spec.count(novel=False) == known
    assert len(spec.objects) == novel + known


def test_scene_file_round_trip(tmp_path):
    spec = generate_scene("gathering", np.random.default_rng(1), num_objects=4)
    path = tmp_path / "scene.txt"
    write_scene_file(spec, str(path))
    again = read_scene_file(str(path))
    assert [o.shape for o in again.objects] == [o.shape for o in spec.objects]
    np.testing.assert_allclose([(o.x, o.y, o.yaw) for o in again.objects], [(o.x, o.y, o.yaw) for o in spec.objects],
                               atol=1e-3)
    assert generate_scene(str(path), np.random.default_rng(0)).objects == again.objects


@pytest.mark.parametrize(("text", "message"), [
    ("cube 0.5 0.0\n", "line 1: expected 5 or 8 fields"),
    ("sphere 0.5 0.0 drop 0\n", "unknown shape 'sphere'"),
    ("cube 0.5 zero drop 0\n", "line 1"),
    ("# only a comment\n", "holds no objects"),
    ("cube 0.5 0.0 drop 0 2 0 0\n", "colours in \\[0, 1\\]"),
    ("missing.urdf 0.5 0 drop 0\n", "does not exist"),
])
def test_bad_scene_files(tmp_path, text, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_scene_file(str(path))


def test_unreadable_scene_file(tmp_path):
    path = tmp_path / "binary.txt"
    path.write_bytes(b"\xff\xfe\x00\x80")
    with pytest.raises(ValueError, match="could not be read"):
        read_scene_file(str(path))


def test_unknown_scenario_and_counts():
    with pytest.raises(ValueError, match="allowed: random, gathering, covering"):
        generate_scene("pile", np.random.default_rng(0))
    with pytest.raises(ValueError, match="num_objects"):
        generate_scene("random", np.random.default_rng(0), num_objects=0)
    with pytest.raises(ValueError, match="unknown shape 'ball'"):
        generate_scene("random", np.random.default_rng(0), object_set=["cube", "ball"])


def test_custom_urdf_and_mesh_objects(tmp_path):
    mesh = tmp_path / "wedge.obj"
    mesh.write_text("v 0 0 0\nv 0.04 0 0\nv 0 0.04 0\nv 0 0 0.03\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    urdf = tmp_path / "block.urdf"
    urdf.write_text(
        '<robot name="block"><link name="base"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        '<visual><geometry><box size="0.03 0.03 0.03"/></geometry></visual>'
        '<collision><geometry><box size="0.03 0.03 0.03"/></geometry></collision></link></robot>'
    )
    with Simulator() as sim:
        for path in (mesh, urdf):
            body = create_object(sim.client, str(path), np.array([0.5, 0, 0.05]), np.array([0, 0, 0, 1.0]))
            assert body >= 0
        broken = tmp_path / "broken.urdf"
        broken.write_text("<robot><link")
        with pytest.raises(ValueError, match="could not be loaded"):
            create_object(sim.client, str(broken), np.array([0.5, 0, 0.05]), np.array([0, 0, 0, 1.0]))
        with pytest.raises(ValueError, match="does not exist"):
            create_object(sim.client, str(tmp_path / "nope.obj"), np.zeros(3), np.array([0, 0, 0, 1.0]))


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(position=(0, 0, 1), target=(0, 0, 1)), "must differ"),
    (dict(position=(0, 0, 1), target=(0, 0, 0), up=(0, 0, 1)), "parallel"),
    (dict(position=(0, 0, 1), target=(0.1, 0, 0), fov_deg=0), "fov_deg"),
    (dict(position=(0, 0, 1), target=(0.1, 0, 0), image_size=(64, -1)), "image_size"),
    (dict(position=(0, 0, 1), target=(0.1, 0, 0), near=0.5, far=0.1), "near < far"),
    (dict(position=(0, float("nan"), 1), target=(0.1, 0, 0)), "finite"),
    (dict(position=(0, 0, 1), target=(0.1, 0, 0), depth_noise=-1), "depth_noise"),
])
def test_bad_camera_configs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CameraConfig(**kwargs)


def test_unknown_rig():
    with pytest.raises(ValueError, match="allowed: dual, single, top"):
        make_rig("stereo")


def _aabb_gap(a, b) -> float:
    """Gap in x-y between two axis-aligned bounding boxes ``(low, high)``, metres (negative: overlap)."""
    return float(np.max(np.maximum(b[0][:2] - a[1][:2], a[0][:2] - b[1][:2])))


def test_packed_scenes_are_seeded_and_put_neighbours_in_contact():
    from sb3_pushgrasp.sim.scenes import PACKED_GAP
    from sb3_pushgrasp.sim.simulator import Simulator

    first = generate_scene("packed", np.random.default_rng(4), num_objects=10)
    assert first == generate_scene("packed", np.random.default_rng(4), num_objects=10)
    assert first.scenario == "packed" and len(first.objects) == 10
    with Simulator() as sim:
        names = build_scene(sim, first)
        assert len(names) == 10
        boxes = [sim.aabb(name) for name in names]
    # Most objects' bounding boxes come within 1 mm of another's (they touch).
    touching = sum(any(_aabb_gap(box, other) <= max(PACKED_GAP, 0.001) for other in boxes if other is not box) for box in boxes)
    assert touching >= 8, touching


def test_challenging_suite_ships_commented_files_that_build_whole():
    from sb3_pushgrasp.sim.scenes import challenging_suite, jitter_scene
    from sb3_pushgrasp.sim.simulator import Simulator

    suite = challenging_suite()
    assert len(suite) >= 10
    for path in suite:
        with open(path, encoding="utf-8") as handle:
            assert handle.readline().startswith("# "), path  # what makes it hard
        spec = read_scene_file(path)
        with Simulator() as sim:
            assert len(build_scene(sim, spec)) == len(spec.objects), path
    spec = read_scene_file(suite[0])
    shifted = jitter_scene(spec, np.random.default_rng(1))
    assert shifted == jitter_scene(spec, np.random.default_rng(1)) and shifted != spec
    offsets = np.array([(a.x - b.x, a.y - b.y) for a, b in zip(shifted.objects, spec.objects, strict=True)])
    assert np.abs(offsets).max() <= 0.003 and np.abs(offsets).max() > 0
    drawn = generate_scene("challenging", np.random.default_rng(2))
    assert len(drawn.objects) >= 4


def test_a_blend_draws_each_episodes_family_by_share_and_names_bad_parts():
    import collections

    from sb3_pushgrasp.sim.scene_families import generate_scene, parse_blend, scene_family

    assert parse_blend("random:3,packed:1") == {"random": 0.75, "packed": 0.25}
    assert parse_blend("random") is None and parse_blend("3U+3K") is None
    rng = np.random.default_rng(0)
    drawn = collections.Counter(generate_scene("random:3,packed:1", rng, 4).scenario for _ in range(400))
    assert set(drawn) == {"random", "packed"} and 0.68 < drawn["random"] / 400 < 0.82
    same = [generate_scene("random:1,packed:1", np.random.default_rng(9), 4) for _ in range(2)]
    assert same[0] == same[1]  # the same seed, the same scene
    assert scene_family("random:1,packed:1").files() == []  # drawn, not played file by file
    for bad, named in (("random:1,pile:2", "unknown: \\['pile'\\]"), ("random:0,packed:0", "not all 0"),
                       ("random:1,random:2", "distinct")):
        with pytest.raises(ValueError, match=named):
            scene_family(bad)


@pytest.mark.parametrize("arrangement", ["scattered", "gathering", "packed"])
def test_table_i_scenes_build_every_shape_in_their_arrangement(arrangement):
    from sb3_pushgrasp.experiments.generalization import table_scene
    from sb3_pushgrasp.sim.simulator import Simulator

    shapes = ["triangle", "semicircle", "cylinder", "l_block", "arch", "cube"]
    for seed in (0, 1):
        spec = table_scene(np.random.default_rng(seed), shapes, arrangement)
        assert spec == table_scene(np.random.default_rng(seed), shapes, arrangement)
        assert sorted(o.shape for o in spec.objects) == sorted(shapes)
        with Simulator() as sim:
            names = build_scene(sim, spec)
            assert len(names) == 6, (arrangement, seed)
            boxes = [sim.aabb(name) for name in names]
        nearest = [min(_aabb_gap(a, b) for b in boxes if b is not a) for a in boxes]
        if arrangement == "scattered":
            assert min(nearest) > 0.005, nearest  # apart: room for a finger on every side
        else:
            assert sum(gap <= 0.004 for gap in nearest) >= 5, nearest  # nearly all touch a neighbour


def test_table_i_scene_names_the_allowed_arrangements():
    from sb3_pushgrasp.experiments.generalization import table_scene

    with pytest.raises(ValueError, match="scattered, gathering, packed, got 'heap'"):
        table_scene(np.random.default_rng(0), ["cube"], "heap")
