"""PyBullet world: clients, settling, cameras and fusion, primitives (headless, small sizes)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SMALL_IMAGE, add_object
from sb3_pushgrasp.sim.cameras import CameraConfig, capture, make_rig
from sb3_pushgrasp.sim.objects import create_object
from sb3_pushgrasp.sim.panda import hand_orientation
from sb3_pushgrasp.sim.primitives import grasp, push
from sb3_pushgrasp.sim.scenes import build_scene, generate_scene
from sb3_pushgrasp.sim.simulator import Simulator
from sb3_pushgrasp.sim.tabletop import Tabletop
from sb3_pushgrasp.vision.heightmap import HeightmapGrid


def test_two_simulators_do_not_share_bodies():
    with Simulator() as first, Simulator() as second:
        body = create_object(first.client, "cube", np.array([0.5, 0.0, 0.0]), np.array([0, 0, 0, 1.0]))
        first.add_body("cube", body, is_object=True)
        assert first.object_names == ["cube"] and second.object_names == []
        assert first.client.getNumBodies() == second.client.getNumBodies() + 1
        with pytest.raises(ValueError, match="no body named 'cube'"):
            second.body("cube")


def test_what_rested_on_a_removed_body_falls():
    """Settled bodies sleep (nothing touches them to wake them): a removal wakes them all."""
    with Simulator() as sim:
        for name, z in (("lower", 0.0005), ("upper", 0.041)):
            body = create_object(sim.client, "cube", np.array([0.5, 0.0, z]), np.array([0, 0, 0, 1.0]))
            sim.add_body(name, body, is_object=True)
        assert sim.settle(max_steps=960).at_rest
        sim.step(600)  # asleep by Bullet's own rule too (2 s still)
        assert sim.pose("upper")[0][2] == pytest.approx(0.06, abs=2e-3)
        sim.remove_body("lower")
        sim.step(120)
        assert sim.pose("upper")[0][2] == pytest.approx(0.02, abs=2e-3)


def test_settle_is_bounded_in_steps():
    with Simulator() as sim:
        body = create_object(sim.client, "cube", np.array([0.5, 0.0, 0.3]), np.array([0, 0, 0, 1.0]))
        sim.add_body("cube", body, is_object=True)
        falling = sim.settle(max_steps=24)
        assert falling.steps == 24 and not falling.at_rest
        rested = sim.settle(max_steps=2000)
        assert rested.at_rest and rested.steps < 2000
        assert sim.pose("cube")[0][2] == pytest.approx(0.02, abs=2e-3)


@pytest.mark.parametrize("substeps", [1, 4])
def test_substeps_split_a_step_without_changing_its_length(substeps):
    """A dropped cube falls g t^2 / 2 in 24 steps (0.1 s) however finely they are solved; the hooks
    run before every sub-step; a step still counts as one."""
    with Simulator() as sim:
        body = create_object(sim.client, "cube", np.array([0.5, 0.0, 0.5]), np.array([0, 0, 0, 1.0]))
        sim.add_body("cube", body, is_object=True)
        calls = []
        sim.before_every_step(lambda: calls.append(1))
        sim.set_substeps(substeps)
        sim.step(24)
        fallen = 0.5 + 0.02 - sim.pose("cube")[0][2]
        assert fallen == pytest.approx(0.5 * 9.81 * 0.1 ** 2, rel=0.05)
        assert len(calls) == 24 * substeps


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "4"])
def test_substeps_must_be_a_positive_integer(bad):
    with Simulator() as sim, pytest.raises(ValueError, match=f"substeps must be a positive integer, got {bad!r}"):
        sim.set_substeps(bad)


def test_cube_appears_at_its_pixels_with_its_height():
    """One 4 cm cube in the fused map at the paper profile (2 mm pixels): +-1 px and +-3 mm."""
    with Tabletop("dual", heightmap_size=224, camera_image_size=(640, 480)) as world:
        x, y = 0.43, 0.07
        add_object(world, "cube", "cube", x, y)
        heightmap, _ = world.observe()
        occupied = heightmap.height > 0.01
        rows, cols = np.nonzero(occupied)
        low_row, low_col = world.grid.world_to_pixel(x - 0.02, y - 0.02)
        high_row, high_col = world.grid.world_to_pixel(x + 0.02 - 1e-9, y + 0.02 - 1e-9)
        assert abs(rows.min() - low_row) <= 1 and abs(rows.max() - high_row) <= 1
        assert abs(cols.min() - low_col) <= 1 and abs(cols.max() - high_col) <= 1
        inner = heightmap.height[low_row + 1:high_row, low_col + 1:high_col]
        np.testing.assert_allclose(inner, 0.04, atol=0.003)


def test_arm_at_home_is_out_of_view():
    with Tabletop("dual", heightmap_size=224, camera_image_size=(640, 480)) as world:
        with_arm, images = world.observe(hide_robot=False)
        hidden, hidden_images = world.observe()  # the default hides the arm while rendering
        world.sim.client.resetBasePositionAndOrientation(world.robot.body, [0, 5.0, 0], [0, 0, 0, 1])
        without_arm, _ = world.observe(hide_robot=False)
        np.testing.assert_array_equal(with_arm.height, without_arm.height)
        np.testing.assert_array_equal(hidden.color, without_arm.color)
        assert not np.array_equal(images[0].rgb, hidden_images[0].rgb)  # the arm is in the picture, not the workspace


@pytest.mark.parametrize("rig", ["dual", "single"])
def test_drawing_the_table_only_under_the_workspace_keeps_the_heightmap(rig):
    """Random scene plus objects on the workspace's edges and corners (the fast profile's sizes):
    the same colours and seen pixels, heights within 1 micrometre (a plane's depth interpolated
    over other triangles), and the whole table back in a picture afterwards."""
    with Tabletop(rig, heightmap_size=112, camera_image_size=(320, 240)) as world:
        world.load_scene(generate_scene("random", np.random.default_rng(5), num_objects=8))
        (x0, x1), (y0, y1) = world.bounds.x, world.bounds.y
        for k, (x, y) in enumerate([(x0 + 0.01, y0 + 0.01), (x1 - 0.01, y1 - 0.01), (x0 + 0.01, 0.0), (0.5, y1 - 0.01)]):
            add_object(world, f"edge{k}", "cylinder", x, y)
        whole, whole_images = world.observe(whole_table=True)
        patch, patch_images = world.observe()
        np.testing.assert_array_equal(patch.color, whole.color)
        np.testing.assert_array_equal(patch.seen, whole.seen)
        np.testing.assert_allclose(patch.height, whole.height, rtol=0, atol=1e-6)
        assert not np.array_equal(patch_images[0].rgb, whole_images[0].rgb)  # the table beyond is gone
        _, again_images = world.observe(whole_table=True)
        np.testing.assert_array_equal(again_images[0].rgb, whole_images[0].rgb)


def test_rigs_see_the_whole_workspace_from_outside():
    for camera in make_rig("dual") + make_rig("single"):
        x, y, _ = camera.position
        assert not (0.276 <= x <= 0.724 and -0.224 <= y <= 0.224), camera.name
    with Tabletop("dual", heightmap_size=112, camera_image_size=SMALL_IMAGE) as world:
        assert world.observe()[0].seen.all()


def test_dual_view_misses_less_than_single_view_on_gathering():
    """Occupied pixels no camera saw, pooled over four gathering scenes (seeds 0-3)."""
    missed = {"dual": 0, "single": 0}
    occupied_total = 0
    for seed in range(4):
        spec = generate_scene("gathering", np.random.default_rng(seed), num_objects=10)
        maps = {}
        for rig in ("top", "dual", "single"):
            with Tabletop(rig, heightmap_size=112, camera_image_size=SMALL_IMAGE) as world:
                world.load_scene(spec)
                maps[rig] = world.observe()[0]
        occupied = maps["top"].height > 0.01
        occupied_total += int(occupied.sum())
        for rig in missed:
            missed[rig] += int((~maps[rig].seen & occupied).sum())
    ratios = {rig: count / occupied_total for rig, count in missed.items()}
    print(f"occupied pixels left empty: dual {ratios['dual']:.3f}, single {ratios['single']:.3f}")
    assert ratios["single"] > ratios["dual"] + 0.02
    assert ratios["dual"] < 0.02


def test_depth_noise_needs_rng_and_changes_depth():
    camera = make_rig("top", image_size=(64, 48))[0]
    noisy = CameraConfig(camera.position, camera.target, camera.up, camera.fov_deg, (64, 48), depth_noise=0.002)
    with Simulator() as sim:
        with pytest.raises(ValueError, match="needs an rng"):
            capture(sim, noisy)
        clean = capture(sim, camera).depth
        rough = capture(sim, noisy, np.random.default_rng(0)).depth
    assert 0.001 < float(np.std(rough - clean)) < 0.003


@pytest.mark.parametrize("shape", ["cube", "cylinder", "hex_prism"])
def test_grasp_isolated_object_succeeds_and_removes_it(table, shape):
    add_object(table, "target", shape, 0.5, -0.05, yaw=0.3)
    top = table.sim.aabb("target")[1][2]
    result = grasp(table.robot, 0.5, -0.05, max(top - 0.03, 0.005), 0.3)
    assert result.executed and result.success, result
    assert result.object_name == "target" and not table.sim.has_body("target")


def test_grasp_on_empty_table_fails(table):
    result = grasp(table.robot, 0.6, 0.1, 0.01, 0.0)
    assert result.executed and not result.success and result.object_name is None


@pytest.mark.parametrize("k", range(4))
def test_push_moves_cube_along_angle(table, k):
    angle = 2 * math.pi * k / 4 + math.pi / 8
    distance = 0.05
    add_object(table, "cube", "cube", 0.5, 0.0)
    start, _ = table.sim.pose("cube")
    direction = np.array([math.cos(angle), math.sin(angle)])
    push_start = start[:2] - 0.04 * direction
    result = push(table.robot, float(push_start[0]), float(push_start[1]), 0.01, angle, distance)
    table.sim.settle()
    moved = table.sim.pose("cube")[0][:2] - start[:2]
    along = float(moved @ direction)
    across = float(abs(moved @ np.array([-direction[1], direction[0]])))
    assert result.executed, result
    assert 0.6 * distance < along < 1.4 * distance, moved
    assert across < 0.4 * distance, moved


def test_scene_generators_keep_objects_in_workspace():
    for scenario in ("random", "gathering", "covering", "3U+3K"):
        spec = generate_scene(scenario, np.random.default_rng(11), num_objects=8)
        with Simulator() as sim:
            names = build_scene(sim, spec)
            assert len(names) >= len(spec.objects) - 1, scenario
            for name in names:
                position, _ = sim.pose(name)
                assert 0.276 <= position[0] <= 0.724 and -0.224 <= position[1] <= 0.224, (scenario, name)


def test_covering_puts_objects_on_top_of_others():
    spec = generate_scene("covering", np.random.default_rng(5), num_objects=8)
    with Simulator() as sim:
        names = build_scene(sim, spec)
        lifted = [name for name in names if sim.aabb(name)[0][2] > 0.015]
    assert lifted, "no object rests on another"


def test_same_seed_same_poses():
    poses = []
    for _ in range(2):
        spec = generate_scene("random", np.random.default_rng(42), num_objects=6)
        with Simulator() as sim:
            names = build_scene(sim, spec)
            poses.append(np.array([sim.pose(name)[0] for name in names]))
    np.testing.assert_array_equal(poses[0], poses[1])


def test_primitive_targets_outside_workspace_or_nan(table):
    with pytest.raises(ValueError, match="outside the workspace"):
        grasp(table.robot, 0.9, 0.0, 0.02, 0.0)
    with pytest.raises(ValueError, match="finite"):
        push(table.robot, float("nan"), 0.0, 0.02, 0.0)
    with pytest.raises(ValueError, match="push distance"):
        push(table.robot, 0.5, 0.0, 0.02, 0.0, distance=-0.1)


def test_heightmap_grid_matches_profile(table):
    assert isinstance(table.grid, HeightmapGrid) and table.grid.size == 112
    assert table.grid.resolution == pytest.approx(0.004)


@pytest.mark.parametrize("z", [0.005, 0.15])
def test_whole_workspace_reachable_hand_down_at_any_yaw(table, z):
    bounds = table.bounds
    for x in bounds.x:
        for y in bounds.y:
            for angle in np.linspace(0, math.pi, 4, endpoint=False):
                _, error = table.robot.solve_ik(np.array([x, y, z]), hand_orientation(table.sim.client, angle))
                assert error < 0.002, (x, y, z, angle, error)


def test_a_world_without_the_arms_visual_meshes_differs_only_in_pictures():
    """The same scene, observation and grasp bit for bit; only a camera that looks at the arm sees
    the difference."""
    outcomes, maps, views = [], [], []
    side = CameraConfig(position=(0.5, -0.8, 0.5), target=(0.3, 0.0, 0.3), fov_deg=70.0, image_size=(64, 48))
    for visuals in (True, False):
        with Tabletop("dual", heightmap_size=32, camera_image_size=SMALL_IMAGE, arm_visuals=visuals) as world:
            world.load_scene(generate_scene("random", np.random.default_rng(3), num_objects=4))
            maps.append(world.observe()[0])
            x, y, _ = world.sim.pose(world.sim.object_names[0])[0]
            top = world.sim.aabb(world.sim.object_names[0])[1][2]
            outcomes.append(grasp(world.robot, float(x), float(y), max(float(top) - 0.03, 0.01), 0.0, world.bounds))
            views.append(capture(world.sim, side).rgb)
    assert outcomes[0] == outcomes[1]
    for field in ("color", "height", "seen"):
        np.testing.assert_array_equal(getattr(maps[0], field), getattr(maps[1], field))
    assert not np.array_equal(views[0], views[1])  # the arm is in this view only with its meshes
