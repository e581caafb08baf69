"""Contact realism (docs/design.md §4a): guarded motions, grip, masses, friction, no reward for losing objects.

Real PyBullet throughout: these tests pin the physics that makes pushing worth it (a grasp into
tight clutter fails, a push that opens a gap makes it succeed).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import add_object
from sb3_pushgrasp.callbacks.grasp_metrics import episode_scores
from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv
from sb3_pushgrasp.envs.wrappers import ChangeReward, PiecewiseReward
from sb3_pushgrasp.sim.contact import DEFAULT_CONTACT, ContactModel
from sb3_pushgrasp.sim.objects import KNOWN_SHAPES, create_object
from sb3_pushgrasp.sim.primitives import grasp, push
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.simulator import Simulator
from sb3_pushgrasp.sim.tabletop import Tabletop

GAP = 0.001  # metres between packed neighbours: the "at most 1 mm"
CUBE = 0.04
# A guarded descent moves at 0.1 m/s; the contact force builds within one 4 ms physics step, so
# the largest force seen may pass the limit before the guard reacts. Stated margin: at most 2x.
FORCE_MARGIN = 2.0


def _grasp_z(world: Tabletop, name: str) -> float:
    """The env's grasp height at an object: 3 cm below its top, at least 1 cm above the table."""
    return max(float(world.sim.aabb(name)[1][2]) - 0.03, 0.01)


def _positions(world: Tabletop) -> dict[str, np.ndarray]:
    return {name: world.sim.pose(name)[0].copy() for name in world.sim.object_names}


def _largest_shift(before: dict[str, np.ndarray], world: Tabletop) -> float:
    """Largest xy displacement (metres) of the objects still in the world since ``before``."""
    return max(float(np.linalg.norm(world.sim.pose(name)[0][:2] - before[name][:2])) for name in world.sim.object_names)


def _packed_row(world: Tabletop, count: int = 5, y: float = 0.0) -> list[float]:
    """``count`` cubes along world x, GAP apart, centred on x = 0.5; their x positions."""
    xs = [0.5 + (k - count // 2) * (CUBE + GAP) for k in range(count)]
    for k, x in enumerate(xs):
        add_object(world, f"cube{k}", "cube", x, y)
    return xs


@pytest.fixture
def world():
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48), arm_visuals=False) as tabletop:
        yield tabletop


def test_scripted_grasp_on_every_isolated_known_shape_succeeds(world):
    """Each known shape alone, at 4 yaws, grasped at its centre across its narrow axis: >= 95 %."""
    outcomes = []
    for name in KNOWN_SHAPES:
        for k in range(4):
            yaw = k * math.pi / 4 + 0.1
            world.load_scene(SceneSpec((), "empty"))  # a fresh world for each grasp
            add_object(world, "target", name, 0.5, 0.0, yaw=yaw)
            low, high = world.sim.aabb("target")
            x, y = (low[:2] + high[:2]) / 2
            result = grasp(world.robot, float(x), float(y), _grasp_z(world, "target"), yaw + math.pi / 2,
                           contact=world.contact)
            outcomes.append(result.success)
    print(f"isolated grasps: {sum(outcomes)}/{len(outcomes)}")
    assert sum(outcomes) >= 0.95 * len(outcomes)


def test_grasp_into_a_packed_row_is_stopped_and_moves_no_neighbour(world):
    xs = _packed_row(world)
    before = _positions(world)
    result = grasp(world.robot, xs[2], 0.0, _grasp_z(world, "cube2"), 0.0, contact=world.contact)
    world.sim.settle()
    limit = DEFAULT_CONTACT.descent_force_limit
    print(f"largest contact force during a grasp descent into a packed row: {result.descent_force:.1f} N "
          f"(limit {limit:g} N)")
    assert not result.success and "descent blocked" in result.reason, result
    assert _largest_shift(before, world) < 0.003
    assert limit < result.descent_force <= FORCE_MARGIN * limit


def test_grasp_at_every_cube_of_a_tight_block_fails_along_both_axes(world):
    for i in range(3):
        for j in range(3):
            add_object(world, f"cube{i}{j}", "cube", 0.5 + (i - 1) * (CUBE + GAP), (j - 1) * (CUBE + GAP))
    before = _positions(world)
    for name in list(before):
        x, y, _ = before[name]
        for angle in (0.0, math.pi / 2):
            result = grasp(world.robot, float(x), float(y), _grasp_z(world, name), angle, contact=world.contact)
            assert not result.success, (name, angle, result)
    world.sim.settle()
    assert len(world.sim.object_names) == 9
    assert _largest_shift(before, world) < 0.003


def test_grasp_across_a_single_row_succeeds(world):
    xs = _packed_row(world)
    result = grasp(world.robot, xs[2], 0.0, _grasp_z(world, "cube2"), math.pi / 2, contact=world.contact)
    assert result.success and result.object_name == "cube2", result


def test_push_that_separates_a_cube_from_the_row_makes_the_same_grasp_succeed(world):
    """The row's end cube: closing along the row, its inner finger lands on the neighbour. Pushed
    sideways out of the row, the same grasp (fingers closing along the row) at its new place succeeds.

    The closed fingers are about 4 cm wide across the stroke, so the stroke runs 1 cm outside the
    cube's centre: at the centre it would also catch the neighbour's corner and drag it along.
    """
    xs = _packed_row(world)
    blocked = grasp(world.robot, xs[4], 0.0, _grasp_z(world, "cube4"), 0.0, contact=world.contact)
    assert not blocked.success and "descent blocked" in blocked.reason, blocked
    pushed = push(world.robot, xs[4] + 0.01, -0.045, 0.01, math.pi / 2, distance=0.09, contact=world.contact)
    world.sim.settle()
    assert pushed.executed, pushed
    position = world.sim.pose("cube4")[0]
    assert position[1] > CUBE + 0.005, position  # clear of its neighbour's side
    assert np.linalg.norm(world.sim.pose("cube3")[0][:2] - [xs[3], 0.0]) < 0.003  # the neighbour stayed
    result = grasp(world.robot, float(position[0]), float(position[1]), _grasp_z(world, "cube4"), 0.0,
                   contact=world.contact)
    assert result.success and result.object_name == "cube4", result


def test_guarded_descent_onto_an_object_stops_near_the_limit(world):
    """Closed fingers descending onto a lone cuboid (a push's descent) stop on its top."""
    add_object(world, "cuboid", "cuboid", 0.5, 0.0)
    robot = world.robot
    result = push(robot, 0.5, 0.0, 0.01, 0.0, contact=world.contact)
    assert not result.executed and "descent blocked" in result.reason, result
    limit = DEFAULT_CONTACT.descent_force_limit
    assert limit < result.peak_force <= FORCE_MARGIN * limit, result
    assert robot.sim.pose("cuboid")[0][2] == pytest.approx(0.015, abs=1e-3)  # not pressed into the table


def test_push_stroke_stops_at_its_force_limit(world):
    """A push that drives a cube against a fixed wall stops there, short of its end."""
    client = world.sim.client
    shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=[0.01, 0.1, 0.03])
    world.sim.add_body("wall", client.createMultiBody(0.0, shape, -1, [0.5575, 0.0, 0.03]))  # mass 0: fixed
    add_object(world, "cube", "cube", 0.5225, 0.0)
    result = push(world.robot, 0.47, 0.0, 0.01, 0.0, distance=0.08, contact=world.contact)
    assert result.executed and "stopped by a contact force" in result.reason, result


def test_grip_force_and_masses_follow_the_contact_model(tmp_path):
    with Simulator() as sim:
        cube = create_object(sim.client, "cube", np.zeros(3), np.array([0, 0, 0, 1.0]))
        arch = create_object(sim.client, "arch", np.array([0.3, 0, 0]), np.array([0, 0, 0, 1.0]),
                             contact=ContactModel(density=700.0))
        def mass(body: int) -> float:
            return sum(sim.client.getDynamicsInfo(body, link)[0] for link in range(-1, sim.client.getNumJoints(body)))

        assert mass(cube) == pytest.approx(0.04 ** 3 * 600.0)
        assert mass(arch) == pytest.approx(KNOWN_SHAPES["arch"].volume * 700.0)
        mesh = tmp_path / "box.obj"
        corners = [(x, y, z) for x in (0, 0.05) for y in (0, 0.05) for z in (0, 0.05)]
        faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
        mesh.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(f"f {a} {b} {c} {d}\n"
                                                                                      for a, b, c, d in faces))
        body = create_object(sim.client, str(mesh), np.array([0.6, 0, 0]), np.array([0, 0, 0, 1.0]))
        assert mass(body) == pytest.approx(0.05 ** 3 * 600.0, rel=0.02)
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48), contact={"grip_force": 50.0}) as world:
        assert world.robot.finger_force == 50.0
    assert DEFAULT_CONTACT.grip_force == 70.0  # the Franka Hand's continuous grasping force


def test_a_cylinder_set_rolling_stops_within_a_few_centimetres():
    with Simulator() as sim:
        lying = np.array(sim.client.getQuaternionFromEuler([math.pi / 2, 0, 0]))  # axis along y
        body = create_object(sim.client, "cylinder", np.array([0.5, 0.0, 0.0]), lying)
        sim.add_body("cylinder", body, is_object=True)
        sim.settle(max_steps=480)
        start = sim.pose("cylinder")[0]
        sim.client.resetBaseVelocity(body, [0.3, 0, 0], [0, 0.3 / 0.02, 0])  # rolling at 0.3 m/s
        settled = sim.settle(max_steps=2400)
        rolled = float(np.linalg.norm(sim.pose("cylinder")[0][:2] - start[:2]))
    print(f"cylinder set rolling at 0.3 m/s stopped after {rolled * 1000:.0f} mm")
    assert settled.at_rest and rolled < 0.06


@pytest.mark.parametrize("bad", [{"descent_force_limit": 0}, {"density": -1.0}, {"grip_force": float("nan")},
                                 {"stiffness": 3.0}, "soft"])
def test_bad_contact_settings_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="contact"):
        ContactModel.from_value(bad)


def _edge_scene(tmp_path) -> str:
    path = tmp_path / "edge.txt"
    path.write_text("cube 0.695 0.0 0.0 0.0\n")
    return str(path)


@pytest.mark.parametrize("wrapper, expected", [(PiecewiseReward, -0.1), (ChangeReward, 0.0), (None, 0.0)])
def test_pushing_a_lone_object_off_the_table_is_a_failure(tmp_path, wrapper, expected):
    base = PushGraspEnv(heightmap_size=32, num_rotations=4, camera_image_size=(64, 48), scenario=_edge_scene(tmp_path),
                        push_distance=0.12)
    env = base if wrapper is None else wrapper(base)
    try:
        env.reset(seed=0)
        row, col = base.world.grid.world_to_pixel(0.635, 0.0)
        _, reward, terminated, _, info = env.step(base.codec.encode("push", 0, int(row), int(col)))
        assert info["objects_out_step"] == 1 and info["objects_out"] == 1 and info["objects_remaining"] == 0
        assert reward == pytest.approx(expected)
        assert terminated  # the table is empty, but it was not cleared:
        assert episode_scores(info["num_objects"], info["objects_grasped"], 1)["completion"] == 0.0
    finally:
        env.close()
