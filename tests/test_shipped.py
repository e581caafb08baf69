"""The shipped fast-profile model (the project's method) loads and grasps a lone cube in the real env."""

from __future__ import annotations

import pytest

from sb3_pushgrasp.envs.registration import METHOD_ENV_ID
from sb3_pushgrasp.experiments.evaluate import env_settings, load_model
from sb3_pushgrasp.experiments.paths import same_file_path
from sb3_pushgrasp.experiments.failure_memory import GreedyActor
from sb3_pushgrasp.experiments.shipped import shipped_model
from sb3_pushgrasp.experiments.train import make_env


LONE_CUBES = ("0.55 0.06 0 30", "0.40 -0.12 0 0", "0.62 0.15 0 75")  # x y z (m) yaw (degrees): three places


@pytest.mark.parametrize("placement", LONE_CUBES)
def test_shipped_model_grasps_a_lone_cube_within_two_actions(tmp_path, placement):
    """Issue 28's lone-cube target for the shipped model, at places and angles of our choosing."""
    scene = tmp_path / "cube.txt"
    scene.write_text(f"cube {placement}\n")
    path = shipped_model()
    env_id, kwargs = env_settings(path, None, str(scene))
    assert env_id == METHOD_ENV_ID and kwargs["heightmap_size"] == 112
    env = make_env(env_id, kwargs)
    actor = GreedyActor(load_model(path, env), env)  # as every evaluation acts
    obs, info = env.reset(seed=0)
    actor.reset()
    assert info["num_objects"] == 1
    outcomes = []
    for _ in range(2):
        obs, _, terminated, truncated, info = env.step(actor(obs))
        outcomes.append((info["primitive"], info["grasp_success"], info["grasped_shape"]))
        if terminated or truncated:
            break
    env.close()
    assert outcomes[-1] == ("grasp", True, "cube") and terminated, f"two actions on a lone cube at {placement}: {outcomes}"


def test_evaluate_and_visualize_default_to_the_shipped_model(tmp_path):
    import json

    import cv2

    from sb3_pushgrasp.cli import main

    assert main(["evaluate", "--episodes", "1", "--output", str(tmp_path / "e.json")]) == 0
    assert same_file_path(json.loads((tmp_path / "e.json").read_text())["model"], shipped_model())
    assert main(["visualize", "--output", str(tmp_path / "q.png")]) == 0
    assert cv2.imread(str(tmp_path / "q.png")).shape[1] == round(4 * 4.6 * 90)  # colour, height, push Q, grasp Q


def test_shipped_model_is_the_best_of_three_seeds_by_training_success():
    """Issues 12 and 28: the shipped model is the best run of the project's method of at least
    three seeds, chosen by `sb3-pushgrasp ship` from the training logs alone."""
    import json

    from sb3_pushgrasp.experiments.ship import SELECTION_RULE
    from sb3_pushgrasp.experiments.shipped import SHIPPED_MODEL

    run = json.loads((SHIPPED_MODEL.parent / "run.json").read_text(encoding="utf-8"))
    selection = run["selected_by"]
    candidates = selection["candidates"]
    assert run["env_id"] == METHOD_ENV_ID and selection["rule"] == SELECTION_RULE
    assert len({c["seed"] for c in candidates}) >= 3 and candidates[0]["seed"] == run["seed"]
    finals = [c["final_rolling_success"] for c in candidates]
    assert finals == sorted(finals, reverse=True)
