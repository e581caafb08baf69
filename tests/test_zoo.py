"""RL-Zoo round trips: train, enjoy, record-video, hyper-parameter search, PostgreSQL-shared studies."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from sb3_pushgrasp.cli import main
from toolkit_helpers import TINY_ENTRY, read_video, tiny_config


def test_zoo_train_enjoy_record_with_pushgrasp_dqn_and_plain_dqn(tmp_path, monkeypatch, capsys):
    config = tiny_config(tmp_path)
    args = ["--env", "PushGrasp-v0", "--gym-packages", "sb3_pushgrasp", "--conf-file", config, "-n", "6",
            "--eval-freq", "-1", "--seed", "0", "--log-interval", "-1"]
    assert main(["zoo", "--algo", "pushgrasp_dqn", "-f", str(tmp_path / "zoo"), *args]) == 0
    assert list((tmp_path / "zoo" / "pushgrasp_dqn").glob("PushGrasp-v0_*/PushGrasp-v0.zip"))
    monkeypatch.delenv("DISPLAY", raising=False)  # enjoy renders 'human' by default: headless here, never a hang
    with pytest.warns(UserWarning, match="needs a display"):
        assert main(["zoo", "enjoy", "--algo", "pushgrasp_dqn", "--env", "PushGrasp-v0", "-f", str(tmp_path / "zoo"),
                     "-n", "3"]) == 0
    # record-video applies the config's env_kwargs (32 x 32 here): a 224 x 224 env would not fit the model.
    assert main(["zoo", "record-video", "--algo", "pushgrasp_dqn", "--env", "PushGrasp-v0", "-f", str(tmp_path / "zoo"),
                 "-n", "2", "-o", str(tmp_path / "videos")]) == 0
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert read_video(video).shape[1:] == (408, 840, 3)
    done = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "dqn", "-f", str(tmp_path / "plain"), *args],
                          capture_output=True, text=True, check=False, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert list((tmp_path / "plain" / "dqn").glob("PushGrasp-v0_*/PushGrasp-v0.zip"))


def optimize_config(tmp_path) -> str:
    """The tiny config with one object and two actions per episode: a trial takes seconds."""
    path = tmp_path / "search.yml"
    entry = {**TINY_ENTRY, "env_kwargs": {**TINY_ENTRY["env_kwargs"], "num_objects": 1, "max_steps": 2}}
    path.write_text(yaml.safe_dump({"PushGrasp-v0": entry}))
    return str(path)


def zoo_search(config: str, folder, storage: str, study: str, algo: str = "pushgrasp_dqn") -> list[str]:
    return [sys.executable, "-m", "sb3_pushgrasp", "zoo", "--algo", algo, "--env", "PushGrasp-v0", "--conf-file", config,
            "-optimize", "--n-trials", "1", "--n-timesteps", "4", "--eval-episodes", "1", "--n-evaluations", "1",
            "--storage", storage, "--study-name", study, "-f", str(folder), "--n-startup-trials", "1"]


def test_optimize_with_pushgrasp_dqn_and_plain_dqn_keeps_the_network(tmp_path):
    """RL-Zoo's -optimize through 'sb3-pushgrasp zoo': trials complete for both algos (RL-Zoo's own
    dqn sampler would set net_arch), sampling the paper's knobs and the reward bands."""
    import optuna

    storage = f"sqlite:///{tmp_path / 'search.db'}"
    for algo in ("pushgrasp_dqn", "dqn"):
        done = subprocess.run(zoo_search(optimize_config(tmp_path), tmp_path / algo, storage, algo, algo),
                              capture_output=True, text=True, check=False, timeout=600)
        assert done.returncode == 0, done.stderr[-3000:]
        (trial,) = optuna.load_study(study_name=algo, storage=storage).trials
        assert trial.state == optuna.trial.TrialState.COMPLETE, (algo, done.stdout[-3000:])
        assert {"learning_rate", "gamma", "batch_size", "band_cut_1", "push_reward_high"} <= set(trial.params)
        assert "net_arch" not in trial.params


def test_two_searches_at_once_share_one_postgresql_study(tmp_path):
    import optuna
    from postgres import postgres_database

    config = optimize_config(tmp_path)
    with postgres_database() as storage:
        # Create the study (and the schema) once first: two processes creating the schema at the
        # same moment race in Optuna's migrations. RL-Zoo then loads the existing study.
        optuna.create_study(study_name="shared", storage=storage, direction="maximize")
        searches = [subprocess.Popen(zoo_search(config, tmp_path / f"search{k}", storage, "shared"),
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k in range(2)]
        outputs = [search.communicate(timeout=600) for search in searches]
        for search, (_, err) in zip(searches, outputs, strict=True):
            assert search.returncode == 0, err[-3000:]
        trials = optuna.load_study(study_name="shared", storage=storage).trials
    assert len(trials) == 2 and all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)


def test_rl_zoo_dqn_sampler_net_arch_is_rejected_clearly():
    from stable_baselines3 import DQN

    from fake_env import BlockGraspEnv
    from sb3_pushgrasp import PushGraspPolicy

    with pytest.raises(ValueError, match=r"no MLP head for net_arch.*sb3-pushgrasp zoo"):
        DQN(PushGraspPolicy, BlockGraspEnv(16, 4), policy_kwargs={"net_arch": [64, 64]})


def test_the_results_configs_are_the_zoo_configs_with_precision_pinned():
    """The grids train what the fast zoo config trains, in fp32: the paper's methods as the zoo's
    (franka_hand/fast_fp32.yml; blend_fp32.yml the same on the blend of scenes), the project's
    method as slot_blend/pads.yml's (issue 46), which grew from blend_fp32.yml's (C + F, the pilot's
    packed_blend.yml) with next_values acted (acted.yml); franka_hand's entry for it is design C, the
    pilot's beside.yml."""
    from pathlib import Path

    results = Path(__file__).resolve().parents[1] / "docs" / "results"
    read = lambda path: yaml.safe_load((results / path).read_text())  # noqa: E731
    zoo = yaml.safe_load((results.parents[1] / "zoo_configs" / "pushgrasp_dqn_fast.yml").read_text())
    grid, blend = read("franka_hand/fast_fp32.yml"), read("blend/blend_fp32.yml")
    assert set(grid) == set(blend) == set(zoo)
    fp32 = lambda entry: {**entry, "policy_kwargs": {**entry["policy_kwargs"], "precision": "fp32"}}  # noqa: E731
    pinned = {env_id: fp32(entry) for env_id, entry in zoo.items()}
    on_blend = lambda entry: {**entry, "env_kwargs": {**entry["env_kwargs"], "scenario": "random:3,packed:1"}}  # noqa: E731
    for env_id in ("PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0"):
        assert grid[env_id] == pinned[env_id], env_id
        assert blend[env_id] == on_blend(pinned[env_id]), env_id
    method = "PushGraspGain-v0"
    # The zoo's method since issue 46: stage pads of the slot blend (docs/results/slot_blend), the
    # acted grid's entry (issue 48: the blend grid's with stored next-state values) with slot scenes
    # in the blend, exploration "access" and the failure memory in training, grasping where pads have room.
    pads = {"exploration": "access", "training_memory": 2, "memory_pushes": "shear", "memory_grasps": "pads"}
    acted = read("acted/acted.yml")[method]
    assert acted == {**blend[method], "next_values": "acted"}
    slots = {**acted["env_kwargs"], "scenario": "random:2,packed:1,slot:1"}
    assert pinned[method] == read("slot_blend/pads.yml")[method] == {**acted, **pads, "env_kwargs": slots}
    assert blend[method] == read("pilot_gain/packed_blend.yml")[method]
    assert blend[method] == on_blend(grid[method])
    assert grid[method] == read("pilot_gain/beside.yml")[method]
