"""PushGraspEnv, the reward wrappers and the registered ids, at tiny sizes."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import sb3_pushgrasp  # noqa: F401  (registers the ids)
from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.envs import ENV_IDS, ChangeReward, PiecewiseReward, PushGraspEnv

TINY = dict(heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=3)


def one_object_scene(tmp_path, shape="cube", x=0.5, y=0.0, count=1) -> str:
    path = tmp_path / "scene.txt"
    lines = [f"{shape} {x + 0.12 * k:.3f} {y} 0 0" for k in range(count)]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def grasp_lone_cube(tmp_path, rotation: int) -> tuple[PushGraspEnv, tuple]:
    """A 64 x 64 env with one cube at (0.5, 0); one grasp at the cube's pixel. Returns env and step result."""
    env = PushGraspEnv(heightmap_size=64, num_rotations=4, camera_image_size=(160, 120), scenario=one_object_scene(tmp_path))
    env.reset(seed=0)
    row, col = env.world.grid.world_to_pixel(0.5, 0.0)
    return env, env.step(env.codec.encode("grasp", rotation, int(row), int(col)))


def centroid(env: PushGraspEnv) -> np.ndarray:
    """(row, col) centroid of the occupied pixels."""
    rows, cols = np.nonzero(env.heightmap.height > 0.01)
    return np.array([rows.mean(), cols.mean()])


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_check_env_for_every_id(env_id):
    env = gym.make(env_id, **TINY)
    check_env(env.unwrapped, skip_render_check=True)
    with pytest.warns(UserWarning):  # SB3 notes the float height map is not a uint8 image
        sb3_check_env(env)
    env.close()


def test_ids_differ_as_the_paper_does():
    variants = {env_id: gym.make(env_id, **TINY) for env_id in ENV_IDS}
    assert len(variants["PushGrasp-v0"].unwrapped.world.cameras) == 2
    assert len(variants["PushGraspSingleView-v0"].unwrapped.world.cameras) == 1
    assert variants["GraspOnly-v0"].unwrapped.codec.primitives == ("grasp",)
    assert variants["GraspOnly-v0"].action_space.n == 4 * 32 * 32
    assert isinstance(variants["PushGrasp-v0"].env.env, PiecewiseReward)  # under the order and checker wrappers
    assert any(isinstance(w, ChangeReward) for w in _wrappers(variants["PushGraspSingleReward-v0"]))
    for env in variants.values():
        env.close()


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


def test_spaces_follow_the_design():
    env = PushGraspEnv(**TINY)
    assert env.observation_space["color"].shape == (3, 32, 32) and env.observation_space["color"].dtype == np.uint8
    assert env.observation_space["height"].shape == (1, 32, 32) and env.observation_space["height"].high.max() == 0.3
    assert env.action_space.n == 2 * 4 * 32 * 32
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()
    half = PushGraspEnv(height_dtype="float16", **TINY)
    assert half.reset(seed=0)[0]["height"].dtype == np.float16
    half.close()


def test_same_seed_same_trajectory():
    runs = []
    for _ in range(2):
        env = gym.make("PushGrasp-v0", **TINY)
        obs, _ = env.reset(seed=5)
        env.action_space.seed(5)
        trajectory = [obs]
        for _ in range(20):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            trajectory.append((obs, reward, info))
            if terminated or truncated:
                trajectory.append(env.reset()[0])
        runs.append(trajectory)
        env.close()
    for first, second in zip(*runs, strict=True):
        assert repr(first) == repr(second)


@pytest.mark.parametrize("num_rotations", [4, 16])
def test_push_moves_along_rotation_angle(tmp_path, num_rotations):
    """The rotation convention end to end: a push at r moves the cube along 2 pi r / R in pixels."""
    env = PushGraspEnv(heightmap_size=64, num_rotations=num_rotations, camera_image_size=(160, 120),
                       scenario=one_object_scene(tmp_path))
    grid = env.world.grid
    for rotation in range(num_rotations):
        env.reset(seed=rotation)
        start = centroid(env)
        angle = env.codec.angle(rotation)
        x, y = grid.pixel_to_world(start[0], start[1])
        row, col = grid.world_to_pixel(x - 0.045 * math.cos(angle), y - 0.045 * math.sin(angle))
        _, _, _, _, info = env.step(env.codec.encode("push", rotation, int(row), int(col)))
        moved = centroid(env) - start  # (d_row, d_col): col grows with x, row with y
        assert info["executed"] and np.hypot(*moved) > 2.0, (rotation, moved)
        error = math.remainder(math.atan2(moved[0], moved[1]) - angle, 2 * math.pi)
        assert abs(error) < math.radians(20), (rotation, math.degrees(error))
    env.close()


def test_grasp_at_cube_succeeds_and_empty_table_fails(tmp_path):
    env = PiecewiseReward(PushGraspEnv(heightmap_size=64, num_rotations=4, camera_image_size=(160, 120),
                                       scenario=one_object_scene(tmp_path, count=2)))
    _, info = env.reset(seed=0)
    assert info["objects_remaining"] == 2
    codec: ActionCodec = env.unwrapped.codec
    row, col = np.round(centroid(env.unwrapped)).astype(int)  # between the two cubes: empty table
    _, reward, _, _, info = env.step(codec.encode("grasp", 0, row, col))
    assert info["grasp_success"] is False and reward == -1.0 and info["objects_remaining"] == 2
    x_pixel = env.unwrapped.world.grid.world_to_pixel(0.5, 0.0)
    _, reward, terminated, _, info = env.step(codec.encode("grasp", 0, int(x_pixel[0]), int(x_pixel[1])))
    assert info["grasp_success"] is True and reward == 1.0
    assert info["grasped_shape"] == "cube" and info["objects_remaining"] == 1 and not terminated
    env.close()


def test_episode_terminates_when_last_object_is_grasped(tmp_path):
    env, (_, reward, terminated, truncated, info) = grasp_lone_cube(tmp_path, rotation=1)
    assert reward == 1.0 and terminated and not truncated
    assert info["objects_remaining"] == 0 and info["objects_grasped"] == 1
    env.close()


def test_truncated_after_max_no_change(tmp_path):
    env = PushGraspEnv(max_no_change=3, scenario=one_object_scene(tmp_path), **{**TINY, "num_objects": 1})
    env.reset(seed=0)
    empty = env.codec.encode("grasp", 0, 30, 30)  # far corner, nothing there
    flags = [env.step(empty)[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    env.close()


def test_truncated_at_max_steps():
    env = PushGraspEnv(max_steps=2, **TINY)
    env.reset(seed=0)
    assert env.step(0)[3] is False
    assert env.step(0)[3] is True
    env.close()


@pytest.mark.parametrize(("tau", "reward"), [
    (0.0, -0.1), (0.0999, -0.1), (0.10, 0.3), (0.2399, 0.3), (0.24, 0.5), (0.3999, 0.5), (0.40, 0.7), (1.0, 0.7),
])
def test_piecewise_bands(tau, reward):
    wrapper = PiecewiseReward(PushGraspEnv(**TINY))
    assert wrapper.reward({"primitive": "push", "change_ratio": tau, "grasp_success": None}) == pytest.approx(reward)
    assert wrapper.reward({"primitive": "grasp", "change_ratio": tau, "grasp_success": True}) == 1.0
    assert wrapper.reward({"primitive": "grasp", "change_ratio": tau, "grasp_success": False}) == -1.0
    wrapper.close()


def test_piecewise_custom_bands_and_change_reward():
    env = PushGraspEnv(**TINY)
    custom = PiecewiseReward(env, bands=[(0.0, 0.5, 0.2), (0.5, 1.0, 0.9)], push_otherwise=-0.5)
    assert custom.reward({"primitive": "push", "change_ratio": 0.5}) == 0.9
    with pytest.raises(ValueError, match="sorted, non-overlapping"):
        PiecewiseReward(env, bands=[(0.2, 0.1, 1.0)])
    single = ChangeReward(env)
    assert single.change_threshold == round(300 * (32 / 224) ** 2)
    assert single.reward({"primitive": "push", "changed_pixels": single.change_threshold + 1}) == 0.5
    assert single.reward({"primitive": "push", "changed_pixels": single.change_threshold}) == 0.0
    assert single.reward({"primitive": "grasp", "grasp_success": False}) == 0.0
    assert single.reward({"primitive": "grasp", "grasp_success": True}) == 1.0
    env.close()


def test_info_keys_and_change_ratio(tmp_path):
    env, (_, _, _, _, info) = grasp_lone_cube(tmp_path, rotation=0)
    expected = {"primitive", "rotation", "pixel", "position", "executed", "grasp_success", "grasped_shape",
                "grasped_object", "target_object", "change_ratio", "changed_pixels", "num_objects",
                "objects_remaining", "objects_grasped", "objects_out"}
    assert expected <= set(info)
    assert info["target_object"] == info["grasped_object"] == "00_cube"
    assert info["change_ratio"] == 1.0  # the only object left: every occupied pixel changed
    assert info["position"][2] == pytest.approx(0.01, abs=0.004)  # 4 cm cube: 3 cm below its top
    env.close()


@pytest.mark.parametrize("bad", [-1, 2 * 4 * 32 * 32, 3.5, float("nan"), "7", np.array([1, 2]), np.array([[3]]),
                                 np.array(2.0), True])
def test_bad_actions_leave_state_unchanged(bad):
    env = PushGraspEnv(**TINY)
    obs, _ = env.reset(seed=1)
    with pytest.raises(ValueError, match=r"\[0, 8192\)|shape \(\) or \(1,\)"):
        env.step(bad)
    np.testing.assert_array_equal(env._observation()["height"], obs["height"])
    assert env.step(np.array([5]))[4]["pixel"] == (0, 5)  # the next valid step works
    env.close()


def test_step_before_reset():
    env = PushGraspEnv(**TINY)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.close()


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(scenario="heap"), "allowed: random, gathering, covering"),
    (dict(cameras="stereo"), "allowed: 'dual', 'single'"),
    (dict(primitives=("push", "poke")), "primitives must be distinct names from"),
    (dict(render_mode="video"), "allowed: None, 'rgb_array', 'human'"),
    (dict(heightmap_size=0), "positive integer"),
    (dict(object_set=["cube", "torus"]), "unknown shape 'torus'"),
])
def test_bad_env_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PushGraspEnv(**{**TINY, **kwargs})


def test_render_rgb_array():
    env = PushGraspEnv(render_mode="rgb_array", **TINY)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (360, 480, 3) and frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def test_codec_round_trip_and_order():
    codec = ActionCodec(("push", "grasp"), 4, 5, 6)
    indices = np.arange(codec.n).reshape(codec.shape)
    for p, r, i, j in [(0, 0, 0, 0), (1, 3, 4, 5), (0, 2, 1, 3), (1, 0, 2, 0)]:
        index = codec.encode(p, r, i, j)
        assert index == indices[p, r, i, j]
        decoded = codec.decode(index)
        assert (decoded.primitive_index, decoded.rotation, decoded.row, decoded.col) == (p, r, i, j)
    assert codec.decode(codec.encode("grasp", 1, 2, 3)).primitive == "grasp"
    assert codec.angle(1) == pytest.approx(math.pi / 2)


def test_codec_splits_and_joins_numpy_and_torch_arrays_as_it_decodes():
    """The one layout for the env (NumPy, ints) and the DQN (torch tensors)."""
    import torch

    codec = ActionCodec(("push", "grasp"), 4, 5, 6)
    flat = np.arange(codec.n)
    expected = np.array([[d.primitive_index, d.rotation, d.row * codec.width + d.col]
                         for d in (codec.decode(int(a)) for a in flat)]).T
    for array in (flat, torch.from_numpy(flat)):
        parts = codec.split(array)
        np.testing.assert_array_equal(np.stack([np.asarray(part) for part in parts]), expected)
        np.testing.assert_array_equal(np.asarray(codec.join(*parts)), flat)
    assert codec.join(1, 3, 29) == codec.encode("grasp", 3, 4, 5) == codec.n - 1


def test_module_prefixed_id_imports_the_package():
    env = gym.make("sb3_pushgrasp:PushGrasp-v0", **TINY)
    assert isinstance(env.unwrapped, PushGraspEnv) and env.unwrapped.codec.num_rotations == 4
    env.close()


def test_target_object_is_the_top_object_under_the_action(tmp_path):
    scene = tmp_path / "stack.txt"
    scene.write_text("cube 0.5 0.0 0 0\ncube 0.5 0.0 drop 0\ncylinder 0.6 0.1 0 0\n")
    env = PushGraspEnv(scenario=str(scene), **TINY)
    env.reset(seed=0)
    assert env.world.object_under(0.5, 0.0) == "01_cube"  # the upper cube of the stack
    assert env.world.object_under(0.6, 0.1) == "02_cylinder"
    assert env.world.object_under(0.4, -0.15) is None  # bare table
    row, col = env.world.grid.world_to_pixel(0.4, -0.15)
    _, _, _, _, info = env.step(env.codec.encode("push", 0, int(row), int(col)))
    assert info["target_object"] is None and info["grasped_object"] is None
    env.close()


def test_a_saved_state_comes_back_until_an_object_leaves_the_table(tmp_path):
    env = PushGraspEnv(heightmap_size=64, num_rotations=4, camera_image_size=(160, 120),
                       scenario=one_object_scene(tmp_path, count=2))
    try:
        with pytest.raises(RuntimeError, match="reset"):
            env.save_state()
        observation, counts = env.reset(seed=0)
        first = env.world.object_names[0]
        pose = env.world.sim.pose(first)[0]
        state = env.save_state()
        row, col = env.world.grid.world_to_pixel(0.44, 0.0)  # 6 cm left of the first cube, pushing it along +x
        info = env.step(env.codec.encode("push", 0, int(row), int(col)))[4]
        assert info["changed_pixels"] > 0 and env._steps == 1
        back, back_counts = env.restore_state(state)
        assert back_counts == counts and env._steps == 0
        for key in observation:
            np.testing.assert_array_equal(back[key], observation[key])
        names = env.world.object_names
        np.testing.assert_array_equal(env.world.sim.pose(first)[0], pose)  # the pushed cube is back
        row, col = env.world.grid.world_to_pixel(0.5, 0.0)
        assert env.step(env.codec.encode("grasp", 0, int(row), int(col)))[4]["grasp_success"]
        assert len(env.world.object_names) == len(names) - 1
        with pytest.raises(ValueError, match="no longer fits this world"):
            env.restore_state(state)  # PyBullet cannot bring the grasped body back
        env.discard_state(state)
        env.discard_state(state)  # freeing twice is harmless
        state = env.save_state()
        env.world.add_object("extra", "cube", 0.6, 0.1)
        with pytest.raises(ValueError, match="entered or left"):
            env.restore_state(state)  # nor a body that came since
    finally:
        env.close()


def test_each_episode_says_which_scene_of_a_blend_it_drew(tmp_path):
    from sb3_pushgrasp.experiments.train import make_env

    kwargs = {**TINY, "scenario": "random:1,slot:1", "max_steps": 1}  # an episode per action
    env = make_env("PushGraspGain-v0", kwargs, log_dir=str(tmp_path), seed=3)
    drawn = []
    try:
        for _ in range(6):
            _, info = env.reset()
            after = env.step(env.action_space.sample())[4]
            assert after["scene"] == info["scene"] in ("random", "slot")
            drawn.append(info["scene"])
    finally:
        env.close()
    assert set(drawn) == {"random", "slot"}
    lines = (tmp_path / "monitor.csv").read_text().splitlines()
    assert lines[1].split(",")[-3:] == ["objects_grasped", "num_objects", "scene"]
    assert [line.split(",")[-1] for line in lines[2:]] == drawn


def test_a_resumed_run_begun_before_the_scene_column_keeps_its_monitor_columns(tmp_path):
    from sb3_pushgrasp.experiments.train import make_env

    old = '#{"t_start": 1.0, "env_id": "PushGraspGain-v0"}\nr,l,t,objects_grasped,num_objects\n-1.0,1,0.5,0,3\n'
    (tmp_path / "monitor.csv").write_text(old)
    env = make_env("PushGraspGain-v0", {**TINY, "max_steps": 1}, log_dir=str(tmp_path), seed=0, append_monitor=True)
    try:
        env.reset()
        env.step(env.action_space.sample())
    finally:
        env.close()
    rows = [line.split(",") for line in (tmp_path / "monitor.csv").read_text().splitlines()[1:]]
    assert rows[0] == ["r", "l", "t", "objects_grasped", "num_objects"] and len(rows) == 3
    assert all(len(row) == 5 for row in rows)
