"""The metrics callback and the sb3-pushgrasp commands end to end, at a tiny size."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
import yaml
from stable_baselines3.common.logger import configure

from fake_env import BlockGraspEnv
from sb3_pushgrasp import PushGraspDQN
from sb3_pushgrasp.callbacks import CSV_COLUMNS, GraspMetricsCallback
from sb3_pushgrasp.experiments.actions_table import action_blocks
from sb3_pushgrasp.cli import main
from sb3_pushgrasp.experiments.config import load_config, parse_kwargs

TINY_ENTRY = {
    "n_timesteps": 10,
    "policy": "PushGraspPolicy",
    "env_kwargs": {"heightmap_size": 32, "num_rotations": 4, "camera_image_size": [160, 120], "num_objects": 3},
    "policy_kwargs": {"num_rotations": 4, "backbone": "small", "input_zoom": 2, "rotation_chunk": 4},
    "learning_starts": 4,
    "batch_size": 2,
    "buffer_size": 50,
    "target_update_interval": 5,
}


def tiny_config(tmp_path, **extra) -> str:
    path = tmp_path / "tiny.yml"
    entries = {env_id: {**TINY_ENTRY, **extra} for env_id in ("PushGrasp-v0", "GraspOnly-v0")}
    path.write_text(yaml.safe_dump(entries))
    return str(path)


def read_video(path) -> np.ndarray:
    """Every frame of a video file, ``(N, H, W, 3)`` uint8 RGB."""
    import imageio.v2 as imageio

    with imageio.get_reader(str(path)) as reader:
        return np.stack([frame for frame in reader])  # not list(reader): its length hint is inf


def read_csv(path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


# -- the callback ---------------------------------------------------------------------------------
def make_callback(group_size: int, csv_path=None) -> tuple[GraspMetricsCallback, PushGraspDQN]:
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(16, 4), policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.set_logger(configure(None, []))
    callback = GraspMetricsCallback(group_size=group_size, rolling_window=4, csv_path=csv_path)
    callback.init_callback(model)
    callback.on_training_start({}, {})
    return callback, model


def info(primitive: str, success: bool | None = None, grasped: int = 0, placed: int = 3) -> dict:
    return {"primitive": primitive, "rotation": 1, "pixel": (2, 3), "grasp_success": success, "change_ratio": 0.2,
            "objects_remaining": placed - grasped, "objects_grasped": grasped, "num_objects": placed}


def feed(callback, model, infos, rewards, dones) -> None:
    model.num_timesteps += len(infos)
    callback.update_locals({"infos": infos, "rewards": np.array(rewards), "dones": np.array(dones)})
    callback.on_step()


def test_callback_groups_rolling_rate_and_episodes_with_two_envs(tmp_path):
    callback, model = make_callback(group_size=2, csv_path=str(tmp_path / "actions.csv"))
    # env 0: fail, success, success (group 1 closes: 2 objects in 3 attempts); env 1: push, success
    feed(callback, model, [info("grasp", False), info("push")], [-1.0, 0.3], [False, False])
    feed(callback, model, [info("grasp", True, 1), info("grasp", True, 1, placed=1)], [1.0, 1.0], [False, True])
    assert callback.group_success == [pytest.approx(2 / 3)]
    assert model.logger.name_to_value["grasp/group_success"] == pytest.approx(2 / 3)
    feed(callback, model, [info("grasp", True, 2, placed=2), info("grasp", False)], [1.0, -1.0], [True, False])
    assert callback.group_success == [pytest.approx(2 / 3)]  # the second group holds 1 of 2 objects so far
    assert model.logger.name_to_value["grasp/rolling_success"] == pytest.approx(3 / 4)  # last 4 attempts: T T T F
    first, second = callback.finished
    assert (second["pushes"], second["grasps"], second["completion"]) == (0, 3, 1.0)  # env 0's episode ended second
    # Rewards are read as float32, as SB3's DummyVecEnv holds them, so 0.3 sums as float32's 0.3.
    assert first == {"pushes": 1, "grasps": 1, "completion": 1.0, "action_efficiency": 0.5,
                     "reward": pytest.approx(1.3, rel=1e-6)}
    assert second["action_efficiency"] == pytest.approx(2 / 3)
    rows = read_csv(tmp_path / "actions.csv")
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 6
    assert [r["episode"] for r in rows] == ["0", "1", "0", "1", "0", "2"]  # env 1 started episode 2
    assert [r["env"] for r in rows] == ["0", "1"] * 3 and rows[0]["step"] == "2"


def test_callback_appends_to_an_existing_csv(tmp_path):
    path = tmp_path / "actions.csv"
    callback, model = make_callback(group_size=100, csv_path=str(path))
    feed(callback, model, [info("grasp", True, 1)], [1.0], [True])
    callback.on_training_end()
    again, model = make_callback(group_size=100, csv_path=str(path))
    feed(again, model, [info("push")], [0.3], [False])
    rows = read_csv(path)
    assert len(rows) == 2 and rows[1]["episode"] == "1"  # no second header, the episode count goes on


# -- configs --------------------------------------------------------------------------------------
def test_config_parsing(tmp_path):
    assert parse_kwargs("dict(backbone='small', num_rotations=4, net=[1, 2])", "policy_kwargs") == {
        "backbone": "small", "num_rotations": 4, "net": [1, 2]}
    import torch

    assert parse_kwargs("dict(optimizer_class=th.optim.Adam)", "policy_kwargs")["optimizer_class"] is torch.optim.Adam
    with pytest.raises(ValueError, match="not a mapping"):
        parse_kwargs("__import__('os').system('true')", "policy_kwargs")
    config = load_config(tiny_config(tmp_path), "PushGrasp-v0")
    assert config.n_timesteps == 10 and config.algorithm_kwargs["learning_starts"] == 4
    with pytest.raises(ValueError, match="no entry for 'PushGraspSingleView-v0'"):
        load_config(tiny_config(tmp_path), "PushGraspSingleView-v0")
    with pytest.raises(ValueError, match="unknown PushGraspDQN arguments \\['learnig_rate'\\]"):
        load_config(tiny_config(tmp_path, learnig_rate=0.1), "PushGrasp-v0")


@pytest.mark.parametrize("name", ["pushgrasp_dqn_fast.yml", "pushgrasp_dqn_paper.yml", "dqn.yml"])
def test_shipped_configs_parse_and_agree(name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "zoo_configs" / name
    for env_id in ("PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0"):
        config = load_config(path, env_id)
        assert config.env_kwargs["num_rotations"] == config.policy_kwargs["num_rotations"]
        assert config.n_timesteps <= 3000


# -- the commands end to end ----------------------------------------------------------------------
def test_train_evaluate_plot_visualize_record(tmp_path, capsys, monkeypatch):
    run = tmp_path / "run"
    config = tiny_config(tmp_path)
    assert main(["train", "--config", config, "--log-dir", str(run), "--timesteps", "10", "--checkpoint-every", "5"]) == 0
    out = capsys.readouterr().out
    assert "step 1/10 (10.0%) | " in out and "step 10/10 (100.0%) | " in out and "actions/s" in out
    rows = read_csv(run / "actions.csv")
    assert tuple(rows[0]) == CSV_COLUMNS and [int(r["step"]) for r in rows] == list(range(1, 11))
    assert (run / "model.zip").exists() and (run / "checkpoints" / "model_10_steps.zip").exists()
    assert (run / "checkpoints" / "model_5_steps.zip").exists()  # every model checkpoint stays; only the newest buffer
    assert sorted(p.name for p in (run / "checkpoints").glob("model_replay_buffer_*.pkl")) == ["model_replay_buffer_10_steps.pkl"]
    assert (run / "checkpoints" / "state_5_steps.pkl").exists() and (run / "checkpoints" / "state_10_steps.pkl").exists()
    assert json.loads((run / "run.json").read_text())["env_kwargs"]["heightmap_size"] == 32

    monkeypatch.chdir(tmp_path)  # evaluate's default output goes to the working directory, never beside the model
    assert main(["evaluate", "--model", str(run / "model.zip"), "--episodes", "2"]) == 0
    assert not (run / "evaluation.json").exists()
    result = json.loads((tmp_path / "evaluation.json").read_text())
    assert {"grasp_success", "completion", "action_efficiency", "actions_per_episode", "pushes_per_episode",
            "per_episode"} <= set(result)
    assert len(result["per_episode"]) == 2 and result["per_episode"][0]["seed"] >= 1_000_000
    out = capsys.readouterr().out
    assert "grasp success" in out and "episode 2/2 (seed 1000001): grasped " in out

    assert main(["plot", str(run), "--output", str(tmp_path / "curve.png"), "--window", "3"]) == 0
    assert cv2.imread(str(tmp_path / "curve.png")).shape == (400, 700, 3)

    assert main(["visualize", "--model", str(run / "model.zip"), "--output", str(tmp_path / "q.png")]) == 0
    picture = cv2.imread(str(tmp_path / "q.png"))
    assert picture.shape == (round(4.6 * 90), round(4 * 4.6 * 90), 3)  # colour, height, push Q, grasp Q

    capsys.readouterr()
    assert main(["record", "--model", str(run / "model.zip"), "--max-actions", "2", "--output", "ep.mp4",
                 "--strip", "strip.png"]) == 0
    summary = capsys.readouterr().out.strip().splitlines()[-1]
    actions = int(summary.split(" in ")[1].split()[0])
    assert 1 <= actions <= 2 and summary.endswith("wrote ep.mp4 and strip.png")
    frames = read_video(tmp_path / "ep.mp4")
    assert frames.shape[1:] == (408, 840, 3) and len(frames) > actions + 10  # views while the arm moves, then the end
    assert cv2.imread(str(tmp_path / "strip.png")).shape == ((actions + 1) * 408, 840, 3)


def test_resume_after_interrupt_continues_without_gap_or_duplicate(tmp_path):
    run = tmp_path / "run"
    interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtFifthStep")
    assert main(["train", "--config", interrupted, "--log-dir", str(run), "--timesteps", "12"]) == 130
    assert (run / "checkpoints" / "model_5_steps.zip").exists() and not (run / "model.zip").exists()
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "12", "--resume"]) == 0
    steps = [int(r["step"]) for r in read_csv(run / "actions.csv")]
    assert steps == list(range(1, 13))
    assert PushGraspDQN.load(run / "model.zip").num_timesteps == 12


def monitor_rows(path) -> list[list[str]]:
    """monitor.csv's episode rows without the wall-clock column."""
    lines = path.read_text().splitlines()[2:]
    return [line.split(",")[:2] + line.split(",")[3:] for line in lines]


def test_resume_is_faithful_same_rows_as_an_uninterrupted_run(tmp_path, capsys):
    """Interrupted at step 6 (Ctrl-C) and resumed, a run logs exactly the rows of one that ran
    through: the same scenes, actions, rewards and episodes (the episode in progress is replayed)."""
    whole, split = tmp_path / "whole", tmp_path / "split"
    args = ["--timesteps", "14", "--checkpoint-every", "100"]
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(whole), *args]) == 0
    interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtSixthStep")
    assert main(["train", "--config", interrupted, "--log-dir", str(split), *args]) == 130
    assert (split / "checkpoints" / "model_6_steps.zip").exists()
    capsys.readouterr()
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(split), *args, "--resume"]) == 0
    assert "resumed from step 6" in capsys.readouterr().out
    assert read_csv(split / "actions.csv") == read_csv(whole / "actions.csv")
    assert monitor_rows(split / "monitor.csv") == monitor_rows(whole / "monitor.csv")
    assert len({(r["episode"], r["primitive"], r["pixel_row"], r["pixel_col"]) for r in read_csv(whole / "actions.csv")}) > 3

    # A hard kill after step 22 (no model.zip; the last checkpoint is step 16): actions.csv and
    # monitor.csv (an episode ended at step 20) are cut back to step 16 and redone once.
    whole22, killed = tmp_path / "whole22", tmp_path / "killed"
    args22 = ["--timesteps", "22", "--checkpoint-every", "8"]
    ten = tiny_config(tmp_path, env_kwargs={**TINY_ENTRY["env_kwargs"], "max_steps": 10})  # episodes of 10 actions
    assert main(["train", "--config", ten, "--log-dir", str(whole22), *args22]) == 0
    assert main(["train", "--config", ten, "--log-dir", str(killed), *args22]) == 0
    assert {p.name for p in (killed / "checkpoints").glob("model_*_steps.zip")} == {"model_8_steps.zip",
                                                                                    "model_16_steps.zip"}
    (killed / "model.zip").unlink()
    assert len(monitor_rows(killed / "monitor.csv")) == 2  # episodes ended at steps 10 and 20
    assert main(["train", "--config", ten, "--log-dir", str(killed), *args22, "--resume"]) == 0
    assert read_csv(killed / "actions.csv") == read_csv(whole22 / "actions.csv")
    assert monitor_rows(killed / "monitor.csv") == monitor_rows(whole22 / "monitor.csv")


def test_env_in_a_worker_process_gives_the_same_run_and_resumes(tmp_path, capsys):
    """--env-process (the env steps in a SubprocVecEnv worker while the next batch's targets are
    computed) logs the rows of an in-process run, and an interrupted one resumes exactly, the
    episode in progress replayed in the worker. One torch thread, so values agree bit for bit."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        whole, split = tmp_path / "whole", tmp_path / "split"
        args = ["--timesteps", "12", "--checkpoint-every", "100"]
        assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(whole), *args]) == 0
        interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtSixthStep")
        assert main(["train", "--config", interrupted, "--log-dir", str(split), *args, "--env-process"]) == 130
        capsys.readouterr()
        assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(split), *args, "--resume",
                     "--env-process"]) == 0
        assert "resumed from step 6" in capsys.readouterr().out
    finally:
        torch.set_num_threads(threads)
    assert read_csv(split / "actions.csv") == read_csv(whole / "actions.csv")
    assert monitor_rows(split / "monitor.csv") == monitor_rows(whole / "monitor.csv")


def test_resume_from_a_checkpoint_made_before_resume_states_and_compact_buffers(tmp_path, capsys):
    """Old checkpoints: a DictReplayBuffer pickle and no state file. They resume, from a fresh scene."""
    import pickle

    from stable_baselines3.common.buffers import DictReplayBuffer

    from sb3_pushgrasp.buffers import CompactReplayBuffer

    run = tmp_path / "run"
    interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtFifthStep")
    assert main(["train", "--config", interrupted, "--log-dir", str(run), "--timesteps", "8"]) == 130
    folder = run / "checkpoints"
    compact = pickle.loads((folder / "model_replay_buffer_5_steps.pkl").read_bytes())
    old = DictReplayBuffer(compact.buffer_size, compact.observation_space, compact.action_space, device="cpu")
    for pos in range(compact.pos):
        obs = {k: v[None] for k, v in compact._decode(int(compact.obs_ids[pos, 0])).items()}
        nxt = {k: v[None] for k, v in compact._decode(int(compact.next_ids[pos, 0])).items()}
        old.add(obs, nxt, compact.actions[pos], compact.rewards[pos], compact.dones[pos], [{}])
    (folder / "model_replay_buffer_5_steps.pkl").write_bytes(pickle.dumps(old))
    (folder / "state_5_steps.pkl").unlink()
    capsys.readouterr()
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "8", "--resume"]) == 0
    assert "no saved random state, so a fresh scene follows" in capsys.readouterr().out
    assert [int(r["step"]) for r in read_csv(run / "actions.csv")] == list(range(1, 9))
    model = PushGraspDQN.load(run / "model.zip")
    assert model.num_timesteps == 8
    assert isinstance(CompactReplayBuffer.from_buffer(old), CompactReplayBuffer)


def test_checkpoints_come_at_absolute_multiples_after_a_resume_and_by_the_clock(tmp_path):
    run = tmp_path / "run"
    interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtFifthStep")
    assert main(["train", "--config", interrupted, "--log-dir", str(run), "--timesteps", "9", "--checkpoint-every", "4"]) == 130
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "9",
                 "--checkpoint-every", "4", "--resume"]) == 0
    names = {p.name for p in (run / "checkpoints").glob("model_*_steps.zip")}
    assert names == {"model_4_steps.zip", "model_5_steps.zip", "model_8_steps.zip"}  # 8, not 5 + 4
    clock = tmp_path / "clock"
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(clock), "--timesteps", "3",
                 "--checkpoint-every", "100", "--checkpoint-minutes", "1e-9"]) == 0
    assert {p.name for p in (clock / "checkpoints").glob("model_*_steps.zip")} == {
        "model_1_steps.zip", "model_2_steps.zip"}  # each between two actions; step 3 ends the run: model.zip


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


# -- bad input ------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv_factory", [
    lambda tmp: ["train", "--env", "Pong-v0", "--config", tiny_config(tmp)],
    lambda tmp: ["train", "--env", "PushGraspSingleView-v0", "--config", tiny_config(tmp)],
    lambda tmp: ["train", "--config", str(tmp / "absent.yml")],
    lambda tmp: ["train", "--config", tiny_config(tmp), "--log-dir", "/proc/forbidden/run"],
    lambda tmp: ["train", "--config", tiny_config(tmp), "--log-dir", str(tmp / "empty"), "--resume"],
    lambda tmp: ["evaluate", "--model", str(tmp / "missing.zip")],
    lambda tmp: ["plot", str(tmp)],
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv_factory):
    assert main(argv_factory(tmp_path)) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_model_that_does_not_fit_the_env(tmp_path, capsys):
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(16, 4), policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.save(tmp_path / "block.zip")
    (tmp_path / "run.json").write_text(json.dumps({"env_id": "PushGrasp-v0", "env_kwargs": TINY_ENTRY["env_kwargs"]}))
    assert main(["evaluate", "--model", str(tmp_path / "block.zip"), "--episodes", "1"]) == 2
    assert "does not fit the env" in capsys.readouterr().err


def test_generalization_and_ablation_commands(tmp_path, capsys):
    config = tiny_config(tmp_path)
    run = tmp_path / "run"
    assert main(["train", "--config", config, "--log-dir", str(run), "--timesteps", "6"]) == 0
    out = tmp_path / "table.json"
    assert main(["generalization", "--model", str(run / "model.zip"), "--appearances", "2", "--output", str(out)]) == 0
    table = json.loads(out.read_text())
    activity = table.pop("activity")
    assert set(table) == set(activity) == {"1U+5K", "3U+3K", "5U+1K"}
    for counts in table.values():
        assert {shape: n for shape, (_, n) in counts.items()} == {"triangle": 2, "semicircle": 2, "cylinder": 2}
        assert all(0 <= k <= n for k, n in counts.values())
    scenes = {"1U+5K": 6, "3U+3K": 2, "5U+1K": 2}  # 6 novel appearances per group, 1, 3 or 5 per scene
    for group, spent in activity.items():
        assert spent["scenes"] == scenes[group] and spent["actions"] == spent["pushes"] + spent["grasps"] >= spent["scenes"]
        assert spent["grasps"] >= sum(k for k, _ in table[group].values())  # every novel grasp was a grasp
        assert 0 <= spent["objects_out"] <= 6 * spent["scenes"]
    printed = capsys.readouterr().out
    assert "| 1U+5K (paper, our method) | 11/30 | 14/30 | 17/30 |" in printed
    assert "| Test group | scenes | actions per scene | pushes | grasps | objects lost |" in printed

    full = tmp_path / "full.yml"
    entries = yaml.safe_load(open(config))
    full.write_text(yaml.safe_dump({env_id: entries["PushGrasp-v0"] for env_id in (
        "PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0")}))
    folder = tmp_path / "ablation"
    assert main(["ablation", "--config", str(full), "--timesteps", "6", "--episodes", "1", "--log-dir", str(folder)]) == 0
    markdown = (folder / "ablation.md").read_text()
    assert "first step at 80% rolling" in markdown
    for paper in ("83.5%", "76.1%", "57.3%", "78.5%"):
        assert paper in markdown
    assert cv2.imread(str(folder / "ablation.png")).shape == (400, 700, 3)
    assert set(json.loads((folder / "ablation.json").read_text())) == {
        "PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0"}

    finished = folder / "GraspOnly-v0" / "model.zip"
    trained_at = finished.stat().st_mtime_ns
    assert main(["ablation", "--config", str(full), "--timesteps", "6", "--episodes", "1", "--log-dir", str(folder),
                 "--methods", "GraspOnly-v0"]) == 0
    assert "GraspOnly-v0: reusing the finished run" in capsys.readouterr().out
    assert finished.stat().st_mtime_ns == trained_at
    assert set(json.loads((folder / "ablation.json").read_text())) == {"GraspOnly-v0"}
    assert main(["ablation", "--config", str(full), "--log-dir", str(folder), "--methods", "Grasp-v9"]) == 2
    assert "Grasp-v9" in capsys.readouterr().err


def test_schedule_gives_each_novel_shape_its_appearances():
    from sb3_pushgrasp.experiments.generalization import schedule

    for per_scene in (1, 3, 5):
        scenes = schedule(per_scene, 30)
        flat = [shape for scene in scenes for shape in scene]
        assert {s: flat.count(s) for s in set(flat)} == {"triangle": 30, "semicircle": 30, "cylinder": 30}
        assert all(len(scene) <= per_scene for scene in scenes)


def test_learning_speed_finds_the_first_full_window_at_the_threshold(tmp_path):
    from sb3_pushgrasp.experiments.ablation import learning_speed

    fields = ["step", "primitive", "grasp_success"]
    outcomes = [False] * 4 + [True] * 6  # attempts 1-10; pushes between them must not count
    with open(tmp_path / "actions.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        step = 0
        for success in outcomes:
            step += 1
            writer.writerow({"step": step, "primitive": "push", "grasp_success": False})
            step += 1
            writer.writerow({"step": step, "primitive": "grasp", "grasp_success": success})
    # over windows of 4 attempts, attempts 4-7 are the first with 3 of 4; attempt 7 is logged at step 14
    assert learning_speed(str(tmp_path), threshold=0.75, window=4) == {"final_rolling_success": 1.0,
                                                                     "steps_to_threshold": 14}
    assert learning_speed(str(tmp_path), threshold=0.75, window=20)["steps_to_threshold"] is None


def test_progress_line_reads_slow_rates_and_eta():
    from types import SimpleNamespace

    from sb3_pushgrasp.callbacks.progress import ProgressCallback, format_duration

    metrics = SimpleNamespace(recent=[True, False, True, True], episodes=[SimpleNamespace(index=3)])
    progress = ProgressCallback(total=3000, every_seconds=60, metrics=metrics)
    progress._start_step, progress._start_time = 40, 1000.0
    progress.num_timesteps = 47  # 7 actions in 100 s: 0.07 actions per second
    line = progress.line(now=1100.0)
    assert line == "step 47/3000 (1.6%) | 14.3 s/action | ETA 11h43m | rolling grasp success 75% (last 4) | episode 3"
    assert format_duration(59) == "59s" and format_duration(61) == "1m01s"


def test_prune_replay_buffers_keeps_the_newest(tmp_path, capsys):
    from sb3_pushgrasp.experiments.train import prune_replay_buffers

    for steps in (5, 10, 100, 50):
        (tmp_path / f"model_replay_buffer_{steps}_steps.pkl").write_bytes(b"x")
    (tmp_path / "model_5_steps.zip").write_bytes(b"x")
    assert prune_replay_buffers(tmp_path, 0) == []
    deleted = prune_replay_buffers(tmp_path, 2)
    assert sorted(p.name for p in deleted) == ["model_replay_buffer_10_steps.pkl", "model_replay_buffer_5_steps.pkl"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "model_5_steps.zip", "model_replay_buffer_100_steps.pkl", "model_replay_buffer_50_steps.pkl"]
    assert main(["train", "--keep-buffers", "-1", "--log-dir", str(tmp_path / "run")]) == 2
    assert "keep_buffers must be >= 0" in capsys.readouterr().err


def test_evaluate_challenging_plays_every_file_and_tables_them(tmp_path, capsys):
    from sb3_pushgrasp.sim.scenes import challenging_suite

    config = tiny_config(tmp_path)
    assert main(["train", "--config", config, "--timesteps", "2", "--log-dir", str(tmp_path / "run"), "--seed", "0"]) == 0
    capsys.readouterr()
    output = tmp_path / "challenging.json"
    assert main(["evaluate", "--model", str(tmp_path / "run" / "model.zip"), "--scenario", "challenging",
                 "--episodes", "1", "--output", str(output)]) == 0
    printed = capsys.readouterr().out
    result = json.loads(output.read_text())
    names = [os.path.splitext(os.path.basename(p))[0] for p in challenging_suite()]
    assert list(result["per_file"]) == names and result["episodes"] == len(names)
    assert all(name in printed for name in names) and "| total |" in printed


def test_actions_table_counts_grasps_pushes_and_repeated_failures(tmp_path, capsys):
    def row(step, primitive, pixel, reward, success=""):
        return {"step": step, "episode": 0, "env": 0, "primitive": primitive, "rotation": 3, "pixel_row": pixel,
                "pixel_col": 7, "reward": reward, "grasp_success": success, "change_ratio": 0.0,
                "objects_remaining": 5}

    rows = [row(1, "grasp", 10, -1.0, "False"), row(2, "grasp", 10, -1.0, "False"),  # step 2 repeats step 1
            row(3, "grasp", 11, 1.0, "True"), row(4, "push", 11, 0.5), row(5, "push", 12, -0.1),
            row(6, "grasp", 12, -1.0, "False")]
    with open(tmp_path / "actions.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    first, second = action_blocks(read_csv(tmp_path / "actions.csv"), block=3)
    assert (first["grasps"], first["grasp_success"], first["push_share"]) == (3, 1 / 3, 0.0)
    assert first["repeat_after_failed_grasp"] == 1 / 3 and first["rewarded_push_share"] is None
    assert (second["first"], second["last"], second["grasps"], second["rewarded_push_share"]) == (4, 6, 1, 0.5)
    assert second["repeat_after_failed_grasp"] == 0.0
    assert main(["actions", str(tmp_path), "--block", "3", "--plot", str(tmp_path / "blocks.png")]) == 0
    assert "| 1–3 | 3 | 33% | 0% | — | 33% |" in capsys.readouterr().out
    import cv2

    assert cv2.imread(str(tmp_path / "blocks.png")).shape == (400, 1100, 3)  # two panels, 11 x 4 in at 100 dpi
    with pytest.raises(ValueError, match="block must be >= 1"):
        action_blocks(rows, block=0)


def test_band_is_dotted_until_every_seed_has_a_full_window():
    from sb3_pushgrasp.experiments.plot import _first_full_window_step

    rate = np.zeros(4)
    seed_a = (np.array([1.0, 3.0, 5.0, 7.0]), rate)  # grasp attempts at these training steps
    seed_b = (np.array([2.0, 4.0, 6.0]), rate[:3])
    assert _first_full_window_step([seed_a, seed_b], window=3) == 6.0  # seed b's third attempt
    assert _first_full_window_step([seed_a, seed_b], window=4) == 7.0  # seed a's fourth attempt (seed b: 6)
    assert _first_full_window_step([seed_a, seed_b], window=5) == 7.0
    assert _first_full_window_step([(np.zeros(0), np.zeros(0))] * 2, window=3) == 1.0  # no grasp yet in any run


def test_each_method_keeps_its_colour_across_figures():
    from sb3_pushgrasp.experiments.figures import label_colour

    actions_figure, sweep_figure = {}, {}
    assert [label_colour(name, actions_figure) for name in ("GraspOnly-v0", "my run", "PushGrasp-v0", "other")] == [
        "C2", "C4", "C0", "C5"]
    assert label_colour("PushGrasp-v0", sweep_figure) == "C0" and label_colour("GraspOnly-v0", sweep_figure) == "C2"
    assert label_colour("my run", actions_figure) == "C4"  # remembered within a figure
