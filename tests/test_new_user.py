"""What a new user hits (issue 13): headless 'human' rendering, object_set strings, closed envs,
quiet scene-file drops, a light start-up."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from sb3_pushgrasp.envs import PushGraspEnv
from sb3_pushgrasp.sim.scenes import generate_scene, read_scene_file
from sb3_pushgrasp.sim.simulator import Simulator, display_problem

TINY = dict(heightmap_size=32, num_rotations=4, camera_image_size=(64, 48), num_objects=2)


def run_python(code: str, env_update: dict[str, str | None] | None = None, timeout: float = 240) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter; a hang fails the test at ``timeout`` seconds."""
    env = dict(os.environ)
    for key, value in (env_update or {}).items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env,
                          timeout=timeout, check=False)


# -- 1. render_mode="human" without a display -------------------------------------------------------
@pytest.mark.parametrize("display", [None, ":97"], ids=["unset", "no-server"])
def test_check_env_with_defaults_passes_without_display(display):
    result = run_python(f"""
        import warnings
        import gymnasium as gym
        from gymnasium.utils.env_checker import check_env
        import sb3_pushgrasp
        env = gym.make("PushGrasp-v0", **{TINY!r})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        print("PASSED")
        print(*[str(w.message) for w in caught], sep="\\n")
    """, {"DISPLAY": display, "WAYLAND_DISPLAY": None})
    assert result.returncode == 0, result.stderr[-3000:]
    assert "PASSED" in result.stdout
    assert "render_mode='human' needs a display" in result.stdout


def test_gui_simulator_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert display_problem() == "no display: $DISPLAY is not set"
    with pytest.raises(RuntimeError, match="needs a display"):
        Simulator(mode="gui")
    monkeypatch.setenv("DISPLAY", "nonsense")
    assert "not of the form" in display_problem()


# -- 5. object_set as a string --------------------------------------------------------------------
def test_object_set_string_is_one_name():
    with pytest.raises(ValueError, match="object_set 'unknown': unknown shape 'unknown'"):
        PushGraspEnv(object_set="unknown", **TINY)
    rng = __import__("numpy").random.default_rng(0)
    assert {o.shape for o in generate_scene("random", rng, 5, "cube").objects} == {"cube"}
    novel = {o.shape for o in generate_scene("random", rng, 12, "novel").objects}
    assert novel <= {"triangle", "semicircle", "cylinder"} and novel


# -- 6. using an env after close() --------------------------------------------------------------------
def test_env_after_close_raises_runtime_error():
    env = PushGraspEnv(**TINY)
    env.reset(seed=0)
    env.close()
    env.close()  # twice is fine
    for call in (lambda: env.reset(seed=1), lambda: env.step(0), env.render):
        with pytest.raises(RuntimeError, match="closed"):
            call()


# -- 4. scene-file objects that cannot be placed ----------------------------------------------------------
def write(path, lines: list[str]) -> str:
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_scene_file_drops_are_named(tmp_path):
    path = write(tmp_path / "mixed.txt", [
        "# a comment",
        "cube 0.50 0.00 drop 0",
        "cube 0.90 0.00 drop 0",  # line 3: beyond x_max
        "cube 0.45 0.05 -0.02 0",  # line 4: below the table
        "cube 0.40 -0.05 0.50 0",  # line 5: above the workspace
    ])
    env = PushGraspEnv(scenario=path, **{**TINY, "num_objects": 1})
    with pytest.warns(UserWarning) as caught:
        _, info = env.reset(seed=0)
    message = str(caught[0].message)
    assert "3 of 4 objects dropped" in message
    assert "line 3 (cube): (0.900, 0.000) is outside the workspace" in message
    assert "line 4 (cube): z -0.020 m is below the table top" in message
    assert "line 5 (cube): z 0.500 m is above the workspace's top" in message
    assert info["num_objects"] == 1
    env.close()


def test_scene_file_stack_that_falls_reports_settling_losses(tmp_path):
    # A leaning tower of six cubes at the workspace's +x edge, and one cube in the middle.
    tower = [f"cube {0.700 + 0.004 * k:.3f} 0.150 {0.041 * k:.3f} {11 * k}" for k in range(6)]
    env = PushGraspEnv(scenario=write(tmp_path / "tower.txt", ["cube 0.5 0.0 drop 0", *tower]), **TINY)
    with pytest.warns(UserWarning, match=r"left the workspace while the scene settled") as caught:
        _, info = env.reset(seed=0)
    dropped = int(str(caught[0].message).split(": ", 1)[1].split(" of ")[0])
    assert dropped >= 1 and info["num_objects"] == 7 - dropped >= 1
    assert "line 1 " not in str(caught[0].message)
    env.close()


def test_scene_file_with_nothing_placeable_is_an_error(tmp_path):
    path = write(tmp_path / "outside.txt", ["cube 0.9 0.0 drop 0", "cube 0.5 0.4 drop 0"])
    assert [o.line for o in read_scene_file(path).objects] == [1, 2]
    env = PushGraspEnv(scenario=path, **TINY)
    with pytest.raises(ValueError, match=r"2 of 2 objects dropped.*line 1 \(cube\).*line 2 \(cube\).*none could be placed"):
        env.reset(seed=0)
    env.close()


# -- 7. a light start-up, quiet PyBullet --------------------------------------------------------------------
def test_help_and_usage_errors_load_neither_torch_nor_pybullet():
    result = run_python("""
        import sys
        from sb3_pushgrasp.cli import main
        for argv in (["--help"], ["train", "--bogus"], ["evaluate", "--episodes", "x"]):
            try:
                main(argv)
            except SystemExit as stop:
                assert stop.code in (0, 2), stop.code
        heavy = sorted(m for m in ("torch", "pybullet", "stable_baselines3") if m in sys.modules)
        print("HEAVY", heavy)
    """)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "HEAVY []" in result.stdout


@pytest.mark.parametrize("module", ["sb3_pushgrasp", "sb3_pushgrasp.policies.q_network", "sb3_pushgrasp.policies.policy",
                                    "sb3_pushgrasp.dqn", "sb3_pushgrasp.buffers"])
def test_importing_the_package_leaves_sb3s_tables_alone_and_pushgrasp_dqn_knows_its_policy(module):
    """No registration by side effect: SB3's DQN keeps its own aliases, PushGraspDQN declares its own."""
    result = run_python(f"""
        import {module}
        from stable_baselines3 import DQN
        from sb3_pushgrasp import PushGraspDQN
        print(sorted(DQN.policy_aliases), PushGraspDQN.policy_aliases['PushGraspPolicy'].__name__)
    """)
    assert result.stdout.strip() == "['CnnPolicy', 'MlpPolicy', 'MultiInputPolicy'] PushGraspPolicy", result.stderr[-2000:]


def test_rl_zoo_route_sb3_first_then_the_package_gives_plain_dqn_the_alias():
    """RL-Zoo's train imports SB3, then ``--gym-packages sb3_pushgrasp``, then builds DQN("PushGraspPolicy")."""
    result = run_python("""
        from stable_baselines3 import DQN
        import sb3_pushgrasp
        print(DQN.policy_aliases['PushGraspPolicy'].__name__)
    """)
    assert result.stdout.strip() == "PushGraspPolicy", result.stderr[-2000:]


def test_gym_make_with_the_module_prefix_needs_no_import():
    result = run_python(f"""
        import gymnasium as gym
        env = gym.make("sb3_pushgrasp:GraspOnly-v0", **{TINY!r})
        print(env.unwrapped.codec.primitives)
        env.close()
    """)
    assert result.stdout.strip().endswith("('grasp',)"), result.stderr[-2000:]


def test_pybullet_start_up_noise_is_suppressed():
    result = run_python(f"""
        from sb3_pushgrasp.envs import PushGraspEnv
        env = PushGraspEnv(**{TINY!r})
        env.reset(seed=0)
        print("done")
    """)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout == "done\n"
    assert "pybullet build time" not in result.stderr and "argv[0]" not in result.stderr


# -- 10. a loaded model is in evaluation mode ---------------------------------------------------------------
def test_loaded_policy_is_in_eval_mode_and_q_maps_leave_batchnorm_alone(tmp_path):
    import numpy as np
    import torch

    from fake_env import BlockGraspEnv
    from sb3_pushgrasp import PushGraspDQN

    env = BlockGraspEnv(16, 4)
    PushGraspDQN("PushGraspPolicy", env, policy_kwargs=dict(num_rotations=4, backbone="small")).save(tmp_path / "m.zip")
    model = PushGraspDQN.load(tmp_path / "m.zip")
    assert not model.policy.training and not model.q_net.training
    norms = [m for m in model.q_net.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    before = [m.running_mean.clone() for m in norms]
    obs, _ = env.reset(seed=0)
    first = model.policy.q_maps(obs)
    assert first.shape == (2, 4, 16, 16) and first.dtype == np.float32  # push, grasp x 4 rotations
    np.testing.assert_array_equal(first, model.policy.q_maps(obs))
    assert all(torch.equal(a, m.running_mean) for a, m in zip(before, norms, strict=True))
    batch = {key: np.stack([value, value]) for key, value in obs.items()}
    np.testing.assert_allclose(model.policy.q_maps(batch)[1], first, rtol=1e-5, atol=1e-6)


# -- 3. pictures and videos: the table as seen from above --------------------------------------------------------
def test_top_down_puts_plus_y_up_and_draws_angles_counter_clockwise():
    import numpy as np

    from sb3_pushgrasp.experiments.topdown import draw_action, top_down
    from sb3_pushgrasp.sim.scenes import ObjectSpec, SceneSpec

    env = PushGraspEnv(**TINY)
    cube = ObjectSpec("cube", 0.62, 0.12, None, 0.0, (1.0, 0.0, 0.0, 1.0))  # +x and +y of the workspace centre
    env.reset(seed=0, options={"scene": SceneSpec((cube,), "one cube")})
    rows, cols = np.nonzero(top_down(env.heightmap.height) > 0.01)
    env.close()
    assert rows.mean() < 16 and cols.mean() > 16  # upper right, as seen from above
    blank = np.zeros((320, 320, 3), np.uint8)
    up = draw_action(blank, "push", 16, 16, np.pi / 2, 32, 0.014, push_distance=0.1)  # 90 deg: along +y
    ys, xs = np.nonzero(up[..., 0])
    assert ys.min() < 160 - 50 and ys.max() < 175 and abs(xs.mean() - 165) < 10  # the arrow points up


def test_figures_draw_maps_from_above_in_world_metres():
    import numpy as np

    from sb3_pushgrasp.experiments.figures import pyplot, top_down_map
    from sb3_pushgrasp.vision.heightmap import DEFAULT_BOUNDS as B

    figure, axis = pyplot().subplots()
    artist = top_down_map(axis, np.zeros((32, 32)), B, "t", cmap="viridis", colorbar="height (cm)", figure=figure)
    assert artist.origin == "lower" and tuple(artist.get_extent()) == (B.x[0], B.x[1], B.y[0], B.y[1])  # row 0 at y_min
    low, high = axis.transData.transform([(B.x[0], B.y[0]), (B.x[1], B.y[1])])
    assert high[0] > low[0] and high[1] > low[1]  # +x to the right, +y up on the page
    assert axis.get_xlabel().startswith("x (m)") and axis.get_ylabel() == "y (m)"
    pyplot().close(figure)
