"""Reading a results folder of ``<env id>/seed_<s>/`` runs (experiments.collected)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_pushgrasp.experiments.collected import evaluated_runs, evaluations, run_seed, seed_folders

ENV_ID = "PushGrasp-v0"


def write_evaluation(folder: Path, seed: int, family: str, grasp_success: float) -> None:
    run = folder / ENV_ID / f"seed_{seed}"
    run.mkdir(parents=True, exist_ok=True)
    (run / f"evaluation_{family}.json").write_text(json.dumps({"grasp_success": grasp_success}), encoding="utf-8")


def test_run_seed_reads_the_folder_name_and_rejects_others() -> None:
    assert run_seed("runs/blend/PushGrasp-v0/seed_12") == 12
    for bad in ("runs/seed_", "runs/seed_x", "runs/run_3"):
        with pytest.raises(ValueError, match="seed_<integer>"):
            run_seed(bad)


def test_seed_folders_are_in_numeric_order_and_filtered_by_a_file(tmp_path: Path) -> None:
    for seed in (10, 2, 0):
        (tmp_path / ENV_ID / f"seed_{seed}").mkdir(parents=True)
    (tmp_path / ENV_ID / "seed_notes").mkdir()
    (tmp_path / ENV_ID / "seed_2" / "actions.csv").write_text("step\n", encoding="utf-8")
    assert [run_seed(path) for path in seed_folders(tmp_path, ENV_ID)] == [0, 2, 10]
    assert [run_seed(path) for path in seed_folders(tmp_path, ENV_ID, holding="actions.csv")] == [2]
    assert seed_folders(tmp_path, "GraspOnly-v0") == []


def test_evaluated_runs_keep_only_runs_with_every_family(tmp_path: Path) -> None:
    write_evaluation(tmp_path, 0, "random", 0.7)
    write_evaluation(tmp_path, 0, "challenging", 0.6)
    write_evaluation(tmp_path, 1, "random", 0.8)
    assert {seed: e["grasp_success"] for seed, e in evaluations(tmp_path, ENV_ID, "random").items()} == {0: 0.7, 1: 0.8}
    runs = evaluated_runs(tmp_path, ENV_ID, ("random", "challenging"))
    assert list(runs) == [0]
    assert runs[0]["challenging"]["grasp_success"] == 0.6


def test_an_unreadable_evaluation_names_its_file(tmp_path: Path) -> None:
    write_evaluation(tmp_path, 3, "random", 0.5)
    broken = tmp_path / ENV_ID / "seed_3" / "evaluation_random.json"
    broken.write_text("{not json", encoding="utf-8")
    with pytest.raises(ValueError, match=r"evaluation_random\.json"):
        evaluations(tmp_path, ENV_ID, "random")
