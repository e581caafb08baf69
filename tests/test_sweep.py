"""sb3-pushgrasp sweep on a local Ray at test sizes: run folders, a resumed run, a failing run
reported while the others finish, the table over seeds."""

from __future__ import annotations

import json
import os

import numpy as np
import yaml

from sb3_pushgrasp.cli import main
from sb3_pushgrasp.experiments.sweep import episodes_per_scene, finished_evaluation
from sb3_pushgrasp.experiments.paths import portable_path, same_file_path
from sb3_pushgrasp.sim.scenes import CHALLENGING, challenging_suite
from toolkit_helpers import TINY_ENTRY, read_csv


def test_sweep_two_methods_two_seeds_on_local_ray(tmp_path, capsys):
    config = tmp_path / "tiny.yml"
    entry = {**TINY_ENTRY, "n_timesteps": 6, "env_kwargs": {**TINY_ENTRY["env_kwargs"], "max_steps": 3}}
    config.write_text(yaml.safe_dump({"PushGrasp-v0": entry, "GraspOnly-v0": entry}))
    runs = tmp_path / "sweep"
    # A killed run of GraspOnly seed 1: checkpointed at step 4, no model.zip. The sweep resumes it.
    interrupted = tmp_path / "interrupted.yml"
    interrupted.write_text(yaml.safe_dump({"GraspOnly-v0": {**entry, "callback": "interrupt.InterruptAtFifthStep"}}))
    killed = runs / "GraspOnly-v0" / "seed_1"
    assert main(["train", "--env", "GraspOnly-v0", "--config", str(interrupted), "--log-dir", str(killed),
                 "--seed", "1", "--timesteps", "6"]) == 130
    capsys.readouterr()
    argv = ["sweep", "--methods", "PushGrasp-v0", "GraspOnly-v0", "PushGraspSingleView-v0", "--seeds", "0", "1",
            "--config", str(config), "--log-dir", str(runs), "--episodes", "2", "--num-cpus", "2", "--progress-seconds", "5"]
    assert main(argv) == 1  # the single-view method has no entry in the config: its runs fail
    out = capsys.readouterr().out
    for method in ("PushGrasp-v0", "GraspOnly-v0"):
        for seed in (0, 1):
            folder = runs / method / f"seed_{seed}"
            assert (folder / "model.zip").exists() and (folder / "evaluation_random.json").exists()
            assert [int(r["step"]) for r in read_csv(folder / "actions.csv")] == list(range(1, 7))
    assert "FAILED: PushGraspSingleView-v0 seed 0: ValueError" in out
    summary = json.loads((runs / "sweep.json").read_text())
    assert set(summary["table"]) == {"PushGrasp-v0", "GraspOnly-v0"} and len(summary["failed"]) == 2
    row = summary["table"]["PushGrasp-v0"]
    assert row["seeds"] == [0, 1] and row["episodes_per_family"] == 2
    value, low, high = row["grasp_success"]
    assert 0.0 <= low <= value <= high <= 1.0
    assert "push + grasp > grasp only" in summary["improvement"]
    assert "| PushGrasp-v0 | 2 | random (2) |" in (runs / "sweep.md").read_text()
    assert "push + grasp > grasp only" in summary["improvement_completion"]
    assert "push + grasp > grasp only" in summary["improvement_per_family"]["random"]["completion"]
    assert (runs / "sweep.png").exists()
    assert "| PushGrasp-v0 | random |" in out and "| PushGrasp-v0 | 0 of 2 | 6 [6, 6] |" in out  # budget: never at 80 %
    # The tables again from the finished runs alone: nothing retrained, nothing re-evaluated.
    evaluated_at = (runs / "PushGrasp-v0" / "seed_0" / "evaluation_random.json").stat().st_mtime_ns
    assert main(["sweep", "--methods", "PushGrasp-v0", "GraspOnly-v0", "PushGraspSingleView-v0", "--seeds", "0", "1",
                 "--log-dir", str(runs), "--episodes", "2", "--report-only"]) == 0
    out = capsys.readouterr().out
    assert (runs / "PushGrasp-v0" / "seed_0" / "evaluation_random.json").stat().st_mtime_ns == evaluated_at
    assert "| GraspOnly-v0 | 2 | random (2) |" in out
    assert f"not finished: PushGraspSingleView-v0 seeds 0, 1 ({runs / 'PushGraspSingleView-v0'})" in out
    assert json.loads((runs / "sweep.json").read_text())["table"]["PushGrasp-v0"]["seeds"] == [0, 1]


def test_a_finished_evaluation_is_reused_only_for_the_same_model_seed_and_episodes(tmp_path):
    model = tmp_path / "model.zip"
    model.write_bytes(b"weights")
    output = tmp_path / "evaluation_random.json"
    assert finished_evaluation(str(output), str(model), 0, 50) is None  # nothing written yet
    summary = {"model": str(model.resolve()), "seed": 0, "episodes": 50, "grasp_success": 0.5}
    output.write_text(json.dumps(summary))
    assert finished_evaluation(str(output), str(model), 0, 50) is None  # made before the failure memory
    output.write_text(json.dumps({**summary, "failure_memory": False}))
    assert finished_evaluation(str(output), str(model), 0, 50) is None  # the bare greedy policy
    output.write_text(json.dumps({**summary, "failure_memory": True}))
    assert finished_evaluation(str(output), str(model), 0, 50)["grasp_success"] == 0.5
    assert finished_evaluation(str(output), str(model), 1, 50) is None  # another seed
    assert finished_evaluation(str(output), str(model), 0, 60) is None  # too few episodes
    output.write_text(json.dumps({**summary, "failure_memory": True, "model": portable_path(str(model))}))
    assert finished_evaluation(str(output), str(model), 0, 50)["grasp_success"] == 0.5  # as evaluate writes it now
    output.write_text(json.dumps({**summary, "failure_memory": True, "model": str(tmp_path / "other.zip")}))
    assert finished_evaluation(str(output), str(model), 0, 50) is None  # another model
    os.utime(model, (output.stat().st_mtime + 10,) * 2)  # the model was retrained after it
    assert finished_evaluation(str(output), str(model), 0, 50) is None


def test_run_files_name_paths_below_the_working_directory_relative(tmp_path, monkeypatch):
    inside = tmp_path / "runs" / "model.zip"
    monkeypatch.chdir(tmp_path)
    assert portable_path(str(inside)) == os.path.join("runs", "model.zip")
    outside = tmp_path.parent / "model.zip"
    assert portable_path(str(outside)) == str(outside)  # no relative path climbing out of the folder
    assert same_file_path("runs/model.zip", str(inside)) and same_file_path(str(inside), "runs/model.zip")
    assert not same_file_path(None, str(inside))
    (tmp_path / "runs").mkdir()
    inside.write_bytes(b"model")
    (tmp_path / "linked").symlink_to(tmp_path / "runs")
    assert same_file_path("linked/model.zip", str(inside)) and same_file_path(str(inside), "linked/model.zip")
    assert not same_file_path("linked/other.zip", str(inside))


def test_the_challenging_suite_gets_enough_episodes_in_all_not_per_file():
    files = len(challenging_suite())
    assert episodes_per_scene("random", 50) == 50
    per_file = episodes_per_scene(CHALLENGING, 50)
    assert per_file * files >= 50 and (per_file - 1) * files < 50


def _grasp_log(folder, outcomes) -> str:
    """A run folder whose actions.csv holds one grasp per step with these outcomes."""
    folder.mkdir()
    with open(folder / "actions.csv", "w", encoding="utf-8") as handle:
        handle.write("step,primitive,grasp_success\n")
        handle.writelines(f"{step},grasp,{success}\n" for step, success in enumerate(outcomes, start=1))
    return str(folder)


def test_steps_to_80_and_60_percent_count_the_budget_where_never_reached(tmp_path):
    from sb3_pushgrasp.experiments.sweep import _convergence, format_sweep

    sure = _grasp_log(tmp_path / "sure", [True] * 250)  # a full 200-attempt window at 100 % from step 200
    sevens = _grasp_log(tmp_path / "sevens", ([True] * 7 + [False] * 3) * 30)  # 70 %: never 80 %, 60 % at step 200
    speed = _convergence([{"log_dir": sure}, {"log_dir": sevens}], reps=200)
    assert speed["runs_reaching"] == 1 and speed["steps"][0] == (200 + 300) / 2  # the budget: 300 actions
    assert speed["at_60"]["runs_reaching"] == 2 and tuple(speed["at_60"]["steps"]) == (200, 200, 200)
    table = {"m": {"seeds": [0, 1], "families": [], "episodes": {}, "per_family": {}, "convergence": speed,
                   "grasp_success": (0, 0, 0), "completion": (0, 0, 0), "action_efficiency": (0, 0, 0)}}
    assert "| m | 1 of 2 | 250 [200, 300] |" in format_sweep({"table": table, "improvement": {}})
    assert "| 2 of 2 | 200 [200, 200] |" in format_sweep({"table": table, "improvement": {}})


def test_comparisons_family_by_family_read_each_methods_own_column():
    from sb3_pushgrasp.experiments.sweep import _improvement_per_family, format_sweep

    # The project's method ahead of grasp only on challenging scenes, behind on random ones; the
    # methods list their families in different orders, and "covering" only one of them has.
    ours = np.array([[0.9, 0.2, 0.5], [0.8, 0.3, 0.5], [0.95, 0.25, 0.5]])  # challenging, random, covering
    theirs = np.array([[0.6, 0.5], [0.7, 0.4], [0.65, 0.45]])  # random, challenging
    table = {"PushGraspGain-v0": {"families": ["challenging", "random", "covering"]},
             "GraspOnly-v0": {"families": ["random", "challenging"]}}
    scores = {metric: {"PushGraspGain-v0": ours, "GraspOnly-v0": theirs} for metric in ("grasp_success", "completion")}
    per_family = _improvement_per_family(scores, table, reps=200)
    assert set(per_family) == {"challenging", "random"}
    label = "project's method > grasp only"
    assert per_family["challenging"]["completion"][label][0] == 1.0
    assert per_family["random"]["grasp_success"][label][0] == 0.0
    printed = format_sweep({"table": {}, "improvement": {}, "improvement_per_family": per_family})
    assert f"| {label} | challenging | 1.000 [1.000, 1.000] | 1.000 [1.000, 1.000] |" in printed
