"""The shipped fast-profile model loads and grasps an isolated cube in the real env."""

from __future__ import annotations

from sb3_pushgrasp.experiments.evaluate import env_settings, load_model
from sb3_pushgrasp.experiments.shipped import shipped_model
from sb3_pushgrasp.experiments.train import make_env


def test_shipped_model_grasps_an_isolated_cube(tmp_path):
    scene = tmp_path / "cube.txt"
    scene.write_text("cube 0.55 0.06 0 30\n")
    path = shipped_model()
    env_id, kwargs = env_settings(path, None, str(scene))
    assert env_id == "PushGrasp-v0" and kwargs["heightmap_size"] == 112
    env = make_env(env_id, kwargs)
    model = load_model(path, env)
    obs, info = env.reset(seed=0)
    assert info["num_objects"] == 1
    first_grasp = None
    for _ in range(3):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, _, info = env.step(int(action))
        if info["primitive"] == "grasp":
            first_grasp = info
            break
    env.close()
    assert first_grasp is not None, "no grasp within three actions"
    assert first_grasp["grasp_success"] is True and first_grasp["grasped_shape"] == "cube" and terminated


def test_evaluate_and_visualize_default_to_the_shipped_model(tmp_path):
    import json

    import cv2

    from sb3_pushgrasp.cli import main

    assert main(["evaluate", "--episodes", "1", "--output", str(tmp_path / "e.json")]) == 0
    assert json.loads((tmp_path / "e.json").read_text())["model"] == shipped_model()
    assert main(["visualize", "--output", str(tmp_path / "q.png")]) == 0
    assert cv2.imread(str(tmp_path / "q.png")).shape[1] == round(4 * 4.6 * 90)  # colour, height, push Q, grasp Q


def test_shipped_model_is_the_best_of_three_seeds_by_training_success():
    """Issue 12: the shipped model is the best PushGrasp-v0 run of at least three seeds, chosen by
    `sb3-pushgrasp ship` from the training logs alone."""
    import json

    from sb3_pushgrasp.experiments.ship import SELECTION_RULE
    from sb3_pushgrasp.experiments.shipped import SHIPPED_MODEL

    run = json.loads((SHIPPED_MODEL.parent / "run.json").read_text(encoding="utf-8"))
    selection = run["selected_by"]
    candidates = selection["candidates"]
    assert run["env_id"] == "PushGrasp-v0" and selection["rule"] == SELECTION_RULE
    assert len({c["seed"] for c in candidates}) >= 3 and candidates[0]["seed"] == run["seed"]
    finals = [c["final_rolling_success"] for c in candidates]
    assert finals == sorted(finals, reverse=True)
