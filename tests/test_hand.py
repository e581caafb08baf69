"""The Franka Hand (docs/design.md §4a): coupled fingers at the hand's speed and force, pads nothing passes into.

Real PyBullet throughout. A learner tries every rotation at every pixel, so the sweep grasps every
catalogue shape alone at the rotations where it fits the opening, at yaws and places of our own.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest

from conftest import add_object
from sb3_pushgrasp.sim.hand import FINGER_SPEED, GRIP_FORCE_PEAK, panda_urdf
from sb3_pushgrasp.sim.lone_grasps import across_extent, fits_opening, sweep
from sb3_pushgrasp.sim.objects import ALL_SHAPES
from sb3_pushgrasp.sim.panda import FINGER_JOINTS, hand_orientation
from sb3_pushgrasp.sim.primitives import grasp
from sb3_pushgrasp.sim.scenes import SceneSpec
from sb3_pushgrasp.sim.tabletop import Tabletop
from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS, HeightmapGrid

PLACES = ((0.5, 0.0), (0.35, -0.16), (0.66, 0.17))  # middle, near-right, far-left corners of the workspace
YAWS = (0.0, math.radians(20), math.radians(45))
MAX_PENETRATION = 0.001  # metres


@pytest.fixture
def world():
    with Tabletop("dual", heightmap_size=32, camera_image_size=(64, 48), arm_visuals=False) as tabletop:
        yield tabletop


def _lone(world: Tabletop, shape: str, x: float, y: float, yaw: float = 0.0) -> None:
    world.load_scene(SceneSpec((), "empty"))
    add_object(world, "target", shape, x, y, yaw)


def _close_at(world: Tabletop, x: float, y: float, z: float, angle: float):
    """Open hand at (x, y, z), fingers along ``angle``: close, recording every step's finger state."""
    robot = world.robot
    orientation = hand_orientation(robot.client, angle)
    robot.set_fingers(0.08)
    joints, _ = robot.solve_ik(np.array([x, y, z]), orientation)
    robot.set_joints(joints)
    positions = []
    world.sim.before_every_step(lambda: positions.append([s[0] for s in robot.client.getJointStates(robot.body, FINGER_JOINTS)]))
    grip = robot.close_gripper()
    positions.append([s[0] for s in robot.client.getJointStates(robot.body, FINGER_JOINTS)])
    return grip, np.array(positions)


@pytest.mark.parametrize("shapes", [["cube", "cuboid", "bar"], ["l_block", "arch", "hex_prism"],
                                    ["triangle", "semicircle", "cylinder"]], ids=["boxes", "compound", "novel"])
def test_every_shape_alone_is_grasped_at_every_rotation_that_fits(world, shapes):
    """3 yaws x every fitting rotation of 16, each yaw at another place: >= 98 % of the grasps hold,
    >= 95 % for each shape; no pad sinks more than 1 mm into anything, no pad ever presses 140 N."""
    grid = HeightmapGrid(DEFAULT_BOUNDS, 112)  # the fast profile's 4 mm pixels: the env's own aim
    results = []
    for k, shape in enumerate(shapes):
        for j, yaw in enumerate(YAWS):
            results += sweep(world, [shape], [PLACES[(j + k) % len(PLACES)]], [yaw], grid=grid)
    by_shape = defaultdict(list)
    for result in results:
        by_shape[result.shape].append(result)
    for shape, tries in by_shape.items():
        held = sum(r.success for r in tries)
        print(f"{shape}: {held}/{len(tries)} held, penetration <= {max(r.penetration for r in tries) * 1e3:.2f} mm, "
              f"pad force <= {max(r.peak_force for r in tries):.0f} N")
        failed = [(r.place, round(math.degrees(r.yaw)), r.rotation, r.reason) for r in tries if not r.success]
        assert held >= 0.95 * len(tries), (shape, failed)
        assert len(tries) >= 3 * 5, shape  # a sweep, not a few lucky angles
    assert sum(r.success for r in results) >= 0.98 * len(results)
    assert max(r.penetration for r in results) <= MAX_PENETRATION
    assert max(r.peak_force for r in results) <= GRIP_FORCE_PEAK


def test_fit_is_the_width_across_the_fingers():
    cube, bar = ALL_SHAPES["cube"], ALL_SHAPES["bar"]
    assert across_extent(cube, 0.0, 0.0, np.zeros(2)) == pytest.approx((0.02, 0.02))
    assert across_extent(cube, 0.0, math.pi / 4, np.zeros(2))[1] == pytest.approx(0.02 * math.sqrt(2))
    assert fits_opening(bar, 0.0, math.pi / 2, np.zeros(2))  # across its 2.5 cm side
    assert not fits_opening(bar, 0.0, 0.0, np.zeros(2))  # along its 9 cm: wider than the 8 cm opening


def test_fingers_are_coupled_and_centre_what_they_close_on(world):
    """A cube 12 mm off the hand's centre along the closing axis ends up centred between the pads:
    the near finger pushes it until the far one meets it, both always at the same opening."""
    _lone(world, "cube", 0.5, 0.012)
    grip, positions = _close_at(world, 0.5, 0.0, 0.02, math.pi / 2)  # fingers close along world y
    assert np.abs(positions[:, 0] - positions[:, 1]).max() < 0.0005
    assert abs(world.sim.pose("target")[0][1]) < 0.002
    assert grip.opening == pytest.approx(0.04, abs=0.001) and grip.penetration <= MAX_PENETRATION


def test_fingers_close_at_the_hands_speed_and_press_with_its_force(world):
    _lone(world, "cuboid", 0.45, 0.1, yaw=0.3)
    grip, positions = _close_at(world, 0.45, 0.1, 0.01, 0.3 + math.pi / 2)  # across its 4 cm side
    speeds = np.abs(np.diff(positions, axis=0)).max(axis=1) * 240.0  # metres per second, per finger
    assert speeds.max() <= 1.05 * FINGER_SPEED
    assert speeds.max() >= 0.9 * FINGER_SPEED  # and it does move at that speed
    robot = world.robot
    pad_forces = [robot._finger_touch(finger)[1] for finger in FINGER_JOINTS]
    assert pad_forces == pytest.approx([robot.finger_force] * 2, rel=0.1)  # 70 N continuous, each pad
    assert grip.peak_force <= GRIP_FORCE_PEAK and grip.penetration <= MAX_PENETRATION


def test_fingers_whose_object_vanishes_close_at_the_hands_speed_not_snap_shut(world):
    """Pressing a cube with 70 N, the pads lose it at once (it is removed, as when they slip off an
    edge): the fingers go on closing but never faster than a real hand's (bare force on a 0.1 kg
    finger would shut them from 4 cm within two steps and throw what is between the pads)."""
    _lone(world, "cube", 0.5, 0.0)
    grip, _ = _close_at(world, 0.5, 0.0, 0.01, 0.0)
    assert grip.opening == pytest.approx(0.04, abs=0.001)
    robot = world.robot
    world.sim.remove_body("target")
    openings = [robot.finger_opening()]
    for _ in range(240):  # bounded: 1 s, five times the time to shut at the hand's speed
        world.sim.step(1)
        openings.append(robot.finger_opening())
    closing = -np.diff(openings) * 240.0 / 2  # metres per second, per finger
    assert closing[0] < 0.25  # the step the pads lost it: braked within a sub-step
    assert closing[2:].max() <= 1.1 * FINGER_SPEED and closing[2:80].min() >= 0.8 * FINGER_SPEED
    assert openings[-1] < 0.001  # and they do shut


def test_a_close_on_nothing_shuts_and_holds_nothing(world):
    world.load_scene(SceneSpec((), "empty"))
    grip, _ = _close_at(world, 0.5, 0.0, 0.05, 0.0)
    assert grip.opening < 0.0005 and grip.peak_force == 0.0
    assert grip.steps < 2 * 240 * 0.04 / FINGER_SPEED  # bounded: well within the time to shut from open


def test_hand_urdf_has_rigid_box_pads(tmp_path):
    text = open(panda_urdf(), encoding="utf-8").read()
    assert "stiffness" not in text and "finger.obj\"/></geometry></collision>" not in text.replace("\n", "")
    assert text.count("<box size=") == 4  # pad and upper finger, for each finger


def test_grasp_result_reports_the_close(world):
    _lone(world, "hex_prism", 0.55, -0.05)
    result = grasp(world.robot, 0.55, -0.05, 0.01, 0.0, contact=world.contact)
    assert result.success and result.grip is not None
    assert 0.036 < result.grip.opening < 0.05 and result.grip.steps > 0
