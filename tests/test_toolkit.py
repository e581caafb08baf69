"""The metrics callback and the sb3-pushgrasp commands end to end, at a tiny size."""

from __future__ import annotations

import csv
import json
import os

import cv2
import numpy as np
import pytest
import yaml
from stable_baselines3.common.logger import configure

from fake_env import BlockGraspEnv
from sb3_pushgrasp import PushGraspDQN
from sb3_pushgrasp.callbacks import CSV_COLUMNS, GraspMetricsCallback
from sb3_pushgrasp.experiments.actions_table import action_blocks, first_step_at, minutes_at_step, plot_action_blocks
from sb3_pushgrasp.cli import main
from sb3_pushgrasp.experiments.config import load_config, parse_kwargs
from toolkit_helpers import TINY_ENTRY, read_csv, read_video, tiny_config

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
    assert (run / "checkpoints" / "model_5_steps.zip").exists()  # every model checkpoint stays; the newest 2 buffers
    assert sorted(p.name for p in (run / "checkpoints").glob("model_replay_buffer_*.pkl")) == [
        "model_replay_buffer_10_steps.pkl", "model_replay_buffer_5_steps.pkl"]
    assert (run / "checkpoints" / "manifest_10_steps.json").exists()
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
    assert main(["generalization", "--model", str(run / "model.zip"), "--appearances", "2", "--output", str(out),
                 "--arrangement", "gathering"]) == 0
    table = json.loads(out.read_text())
    assert table.pop("arrangement") == "gathering"
    activity, aims = table.pop("activity"), table.pop("aims")
    assert set(table) == set(activity) == set(aims) == {"1U+5K", "3U+3K", "5U+1K"}
    for group, shapes in aims.items():  # the strict count: never above the lenient one
        for shape, aimed in shapes.items():
            assert aimed["first_held"] <= min(aimed["held"], table[group][shape][0]) and aimed["held"] <= aimed["attempts"]
        assert sum(aimed["attempts"] for aimed in shapes.values()) <= activity[group]["grasps"]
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
    assert "| Test group | shape | held at the first grasp aimed at it |" in printed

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


def test_aims_count_each_grasp_at_a_novel_object_and_only_the_first_as_first():
    from sb3_pushgrasp.experiments.generalization import NOVEL, _count_aim, format_aims

    def grasp(target, held=None):
        return {"primitive": "grasp", "target_object": target, "grasp_success": held is not None, "grasped_object": held}

    steps = [grasp("00_triangle"), grasp("00_triangle", "00_triangle"),  # held at the second try
             grasp("01_cylinder", "02_cube"),  # aimed at the cylinder, held its neighbour
             {"primitive": "push", "target_object": "01_cylinder"}, grasp("02_cube", "02_cube"), grasp(None),
             grasp("03_cylinder", "03_cylinder"), grasp("03_cylinder")]  # the last one is not a first try
    aimed, tried = {shape: {"attempts": 0, "held": 0, "first_held": 0} for shape in NOVEL}, set()
    for info in steps:
        _count_aim(aimed, tried, info)
    assert aimed == {"triangle": {"attempts": 2, "held": 1, "first_held": 0},
                     "semicircle": {"attempts": 0, "held": 0, "first_held": 0},
                     "cylinder": {"attempts": 3, "held": 1, "first_held": 1}}
    table = {"3U+3K": {"triangle": [1, 1], "semicircle": [0, 1], "cylinder": [2, 2]}}
    printed = format_aims({"3U+3K": aimed}, table)
    assert "| 3U+3K | cylinder | 1/2 | 3 | 1 | 33 % |" in printed and "| 3U+3K | semicircle | 0/1 | 0 | 0 | - |" in printed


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
    assert result["env_kwargs"]["scenario"] == os.path.relpath(challenging_suite()[0])  # no machine path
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
    assert "| 1–3 | 3 | 33% | 0% | — | 33% |\n" in capsys.readouterr().out  # no monitor.csv: no episode columns
    (tmp_path / "monitor.csv").write_text('#{"t_start": 0}\nr,l,t,objects_grasped,num_objects\n'
                                          "1,2,0.1,3,3\n-1,1,0.2,1,3\n2,3,0.3,3,3\n")  # episodes end at steps 2, 3, 6
    assert main(["actions", str(tmp_path), "--block", "3"]) == 0
    table = capsys.readouterr().out
    assert "| 1–3 | 3 | 33% | 0% | — | 33% | 2 | 50% |" in table and "| 4–6 | 1 | 0% | 67% | 50% | 0% | 1 | 100% |" in table
    rows_read = read_csv(tmp_path / "actions.csv")
    assert first_step_at(rows_read, 0.5, window=2) == 3 and first_step_at(rows_read, 0.6, window=2) is None
    assert minutes_at_step(str(tmp_path), 3) * 60 == pytest.approx(0.2)  # the second episode's end
    assert minutes_at_step(str(tmp_path), 4) * 60 == pytest.approx(0.2 + 0.1 / 3)  # a third of the way to the third's
    assert minutes_at_step(str(tmp_path), 7) is None  # past the last episode
    assert main(["actions", str(tmp_path), "--summary", "4"]) == 0  # steps 3-6: 2 grasps, 2 pushes, 2 episodes ended
    assert f"| {tmp_path} | 6 | 2 | 50% | 50% | 50% | 2 | 50% | — |" in capsys.readouterr().out  # ends at 3 (1 of 3), 6
    import cv2

    height, width, _ = cv2.imread(str(tmp_path / "blocks.png")).shape  # two panels, 11 x 4 in at 100 dpi,
    assert 350 <= height <= 400 and width >= 1000  # cropped to what is drawn, the legend beside them
    with pytest.raises(ValueError, match="block must be >= 1"):
        action_blocks(rows, block=0)
    with pytest.raises(ValueError, match="labels must name every run: 2 labels for 1 runs"):
        plot_action_blocks([str(tmp_path)], str(tmp_path / "labelled.png"), 3, labels=["a", "b"])
    assert plot_action_blocks([str(tmp_path)], str(tmp_path / "labelled.png"), 3, labels=["design A"])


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
        "C2", "C5", "C0", "C6"]  # C4 is the project's method's, free or not
    assert label_colour("PushGrasp-v0", sweep_figure) == "C0" and label_colour("GraspOnly-v0", sweep_figure) == "C2"
    assert label_colour("PushGraspGain-v0", sweep_figure) == "C4"
    assert label_colour("my run", actions_figure) == "C5"  # remembered within a figure
