"""Walls, the slot family (bars packed between rails) and the scene oracles, in PyBullet."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv
from sb3_pushgrasp.experiments.oracles import grasp_candidates, grasp_only_search, push_grasp_search
from sb3_pushgrasp.sim.scenes import (
    SCENE_FAMILIES,
    ObjectSpec,
    SceneSpec,
    WallSpec,
    build_scene,
    generate_scene,
    jitter_scene,
    read_scene_file,
    slot_scene,
    slot_suite,
    write_scene_file,
)
from sb3_pushgrasp.sim.simulator import Simulator

SMALL = dict(heightmap_size=112, camera_image_size=(160, 120))


def _across(spec: SceneSpec, obj: ObjectSpec) -> float:
    """Distance (metres) of an object's centre from the line of its nearest wall."""
    wall = min(spec.walls, key=lambda w: math.hypot(w.x - obj.x, w.y - obj.y))
    return abs(-(obj.x - wall.x) * math.sin(wall.yaw) + (obj.y - wall.y) * math.cos(wall.yaw))


def test_walls_round_trip_through_a_scene_file_and_bad_wall_lines_are_named(tmp_path):
    spec = slot_scene(np.random.default_rng(3), bars=4)
    assert len(spec.walls) == 2 and [o.shape for o in spec.objects][:4] == ["bar"] * 4
    path = tmp_path / "slot.txt"
    write_scene_file(spec, str(path), comment="four bars")
    back = read_scene_file(str(path))
    assert len(back.walls) == 2 and len(back.objects) == len(spec.objects)
    for a, b in zip(back.walls, spec.walls, strict=True):
        assert a.line is not None
        assert np.allclose([a.x, a.y, a.length, a.thickness, a.height], [b.x, b.y, b.length, b.thickness, b.height],
                           atol=1e-4)
        assert math.isclose(a.yaw, b.yaw, abs_tol=1e-3)
    bad = tmp_path / "bad.txt"
    bad.write_text("cube 0.5 0 0 0\nwall 0.5 0.1 0 0.1 0.01\n")
    with pytest.raises(ValueError, match="line 2: a wall needs 6 or 9 fields"):
        read_scene_file(str(bad))
    bad.write_text("cube 0.5 0 0 0\nwall 0.5 0.1 0 0.1 0.01 high\n")
    with pytest.raises(ValueError, match="line 2"):
        read_scene_file(str(bad))


@pytest.mark.parametrize(("wall", "message"), [
    (WallSpec(0.5, 0.1, 0.0, 0.1, 0.01, 0.2), "above the 0.1 m"),
    (WallSpec(0.5, 0.1, 0.0, -0.1, 0.01, 0.04), "must be positive"),
    (WallSpec(0.9, 0.1, 0.0, 0.1, 0.01, 0.04), "outside the workspace"),
])
def test_a_wall_that_cannot_be_built_is_an_error_naming_it(wall, message):
    spec = SceneSpec((ObjectSpec("cube", 0.5, 0.0, 0.0, 0.0, (1, 0, 0, 1)),), "test", (wall,))
    with Simulator() as sim, pytest.raises(ValueError, match=f"wall 0: .*{message}"):
        build_scene(sim, spec)


def test_walls_are_fixed_bodies_seen_by_the_cameras_and_never_counted_as_objects():
    spec = read_scene_file(slot_suite()[0])
    env = PushGraspEnv(**SMALL)
    try:
        observation, info = env.reset(options={"scene": spec})
        assert info["num_objects"] == info["objects_remaining"] == len(spec.objects)
        walls = [n for n in env.world.sim.body_names if n.startswith("wall_")]
        assert len(walls) == 2 and not set(walls) & set(env.world.object_names)
        before = [env.world.sim.pose(n)[0] for n in walls]
        height = observation["height"][0]
        for wall in spec.walls:  # the rail's middle is seen at its height
            row, col = env.world.grid.world_to_pixel(wall.x, wall.y)
            assert abs(float(height[row, col]) - wall.height) < 0.005
            assert env.world.object_under(wall.x, wall.y) is None  # no grasp target
        # a push straight into a rail's side moves no rail
        wall = spec.walls[0]
        away = np.array([-math.sin(wall.yaw), math.cos(wall.yaw)])
        middle = np.mean([[o.x, o.y] for o in spec.objects[:3]], axis=0)
        side = 1 if np.dot([wall.x - middle[0], wall.y - middle[1]], away) > 0 else -1
        start = np.array([wall.x, wall.y]) + side * 0.03 * away
        row, col = env.world.grid.world_to_pixel(*start)
        rotation = round((math.atan2(-side * away[1], -side * away[0]) % (2 * math.pi)) / (math.pi / 8)) % 16
        env.step(env.codec.encode("push", rotation, int(row), int(col)))
        after = [env.world.sim.pose(n)[0] for n in walls]
        assert np.allclose(before, after, atol=1e-9)
    finally:
        env.close()


def test_the_slot_family_is_registered_seeded_and_ships_files_that_build_whole():
    family = SCENE_FAMILIES["slot"]
    assert family.files() == slot_suite() and len(slot_suite()) >= 8
    first, again = (generate_scene("slot", np.random.default_rng(5)) for _ in range(2))
    assert first == again and first != generate_scene("slot", np.random.default_rng(6))
    counts = {sum(o.shape == "bar" for o in generate_scene("slot", np.random.default_rng(s)).objects) for s in range(30)}
    assert counts == {3, 4, 5}
    for path in slot_suite():
        with open(path, encoding="utf-8") as handle:
            assert handle.readline().startswith("# slot"), path
        spec = read_scene_file(path)
        with Simulator() as sim:
            assert len(build_scene(sim, spec)) == len(spec.objects), path


def test_jitter_slides_slot_bars_along_their_rails_and_keeps_the_rails():
    spec = read_scene_file(slot_suite()[3])
    shifted = jitter_scene(spec, np.random.default_rng(1))
    assert shifted.walls == spec.walls and shifted != spec
    for a, b in zip(shifted.objects, spec.objects, strict=True):
        assert math.isclose(_across(spec, a), _across(spec, b), abs_tol=1e-9)
        assert 0 < math.hypot(a.x - b.x, a.y - b.y) <= 0.003


def test_the_grasps_a_slot_offers_first_hold_nothing():
    spec = read_scene_file(slot_suite()[1])  # three bars, nothing loose
    env = PushGraspEnv(primitives=("grasp",), **SMALL)
    try:
        height = env.reset(options={"scene": spec})[0]["height"][0].astype(np.float32)
        candidates = grasp_candidates(env, height)
        assert len(candidates) >= 20  # every rotation over the bars that lenient pads allow
        for action in candidates[:4]:  # the strictly graspable first: the likeliest to hold
            env.reset(options={"scene": spec})
            assert env.step(action)[4]["grasp_success"] is False
    finally:
        env.close()


def test_the_oracles_clear_loose_objects_with_grasps_alone():
    spec = SceneSpec((ObjectSpec("cube", 0.45, -0.05, 0.0, 0.3, (1, 0, 0, 1)),
                      ObjectSpec("cuboid", 0.58, 0.08, 0.0, 1.0, (0, 1, 0, 1))), "loose")
    env = PushGraspEnv(primitives=("grasp",), **SMALL)
    try:
        candidates = grasp_candidates(env, env.reset(options={"scene": spec})[0]["height"][0].astype(np.float32))
        assert candidates and all(env.codec.decode(a).primitive == "grasp" for a in candidates)
        found = grasp_only_search(env, spec, budget=60)
        assert found.cleared and found.grasped == 2 and found.pushes == 0
        assert len(found.actions) == 2 and found.simulated <= 60
        with pytest.raises(ValueError, match="push primitive"):
            push_grasp_search(env, spec)
    finally:
        env.close()


@pytest.mark.slow
def test_a_slot_needs_a_push_grasping_alone_clears_nothing():
    spec = read_scene_file(slot_suite()[1])  # three bars, nothing loose
    grasp_env, both_env = PushGraspEnv(primitives=("grasp",), **SMALL), PushGraspEnv(**SMALL)
    try:
        alone = grasp_only_search(grasp_env, spec, budget=400)
        assert alone.exhausted and not alone.cleared and alone.grasped == 0
        pushed = push_grasp_search(both_env, spec, budget=1000)
        assert pushed.cleared and pushed.pushes >= 1
    finally:
        grasp_env.close()
        both_env.close()
