"""sb3-pushgrasp ship: the best finished run by its training log becomes the model that evaluate
uses without --model; bad run folders are refused by name."""

from __future__ import annotations

import csv
import json
import os
import shutil

import pytest

from sb3_pushgrasp.cli import main
from sb3_pushgrasp.experiments.evaluate import env_settings
from sb3_pushgrasp.experiments.ship import choose_run
from toolkit_helpers import tiny_config

FIELDS = ["step", "episode", "env", "primitive", "rotation", "pixel_row", "pixel_col", "reward", "grasp_success",
          "change_ratio", "objects_remaining"]


def write_training_log(run_dir, successes: int, attempts: int = 200) -> None:
    """An actions.csv of ``attempts`` grasps, the first ``successes`` of them successful."""
    with open(run_dir / "actions.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, FIELDS)
        writer.writeheader()
        for step in range(1, attempts + 1):
            success = step <= successes
            writer.writerow({"step": step, "episode": 0, "env": 0, "primitive": "grasp", "rotation": 0, "pixel_row": 1,
                             "pixel_col": 1, "reward": 1.0 if success else -1.0, "grasp_success": success,
                             "change_ratio": 0.0, "objects_remaining": 3})


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """Two real tiny PushGraspGain-v0 runs (seeds 0 and 1, the method the package ships) and one GraspOnly-v0 run."""
    root = tmp_path_factory.mktemp("ship")
    config = tiny_config(root, n_timesteps=4)
    for env_id, seed in (("PushGraspGain-v0", 0), ("PushGraspGain-v0", 1), ("GraspOnly-v0", 0)):
        assert main(["train", "--env", env_id, "--config", config, "--seed", str(seed),
                     "--log-dir", str(root / env_id / f"seed_{seed}")]) == 0
    return root


@pytest.mark.xdist_group("two_runs")  # one worker trains the module's runs once
def test_ship_copies_the_run_with_the_best_training_success(two_runs, tmp_path, capsys):
    seeds = [two_runs / "PushGraspGain-v0" / "seed_0", two_runs / "PushGraspGain-v0" / "seed_1"]
    output = tmp_path / "models" / "shipped.zip"
    for better in (1, 0):
        write_training_log(seeds[better], successes=120)
        write_training_log(seeds[1 - better], successes=80)
        assert main(["ship", *map(str, seeds), "--output", str(output)]) == 0
        assert output.read_bytes() == (seeds[better] / "model.zip").read_bytes()
        umask = os.umask(0)
        os.umask(umask)
        assert output.stat().st_mode & 0o777 == 0o666 & ~umask  # as any new file, not mkstemp's 0600
        run = json.loads((output.parent / "run.json").read_text())
        assert run["seed"] == better and run["env_id"] == "PushGraspGain-v0"
        assert [c["final_rolling_success"] for c in run["selected_by"]["candidates"]] == [0.6, 0.4]
        assert run["made_by"].startswith("sb3-pushgrasp ship ")
        assert f"| {seeds[better]} | {better} | 60.0% |" in capsys.readouterr().out
    # The shipped copy carries its settings: evaluate reads them from the run.json beside it.
    env_id, kwargs = env_settings(str(output), None, None)
    assert env_id == "PushGraspGain-v0" and kwargs["heightmap_size"] == 32


@pytest.mark.xdist_group("two_runs")
def test_a_tie_goes_to_the_earlier_first_step_at_80_percent(two_runs):
    seeds = [two_runs / "PushGraspGain-v0" / "seed_0", two_runs / "PushGraspGain-v0" / "seed_1"]
    write_training_log(seeds[0], successes=200, attempts=200)  # 100 % from its first full window (step 200)
    write_training_log(seeds[1], successes=200, attempts=300)  # ends at 100 % too, but...
    with open(seeds[1] / "actions.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows[:100]:  # ...starts with 100 failures: 160 of the last 200 first at step 260
        row["grasp_success"], row["reward"] = "False", "-1.0"
    for row in rows[100:]:
        row["grasp_success"], row["reward"] = "True", "1.0"
    with open(seeds[1] / "actions.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    chosen, ranked = choose_run([str(seeds[1]), str(seeds[0])])
    assert chosen["seed"] == 0 and [c["steps_to_threshold"] for c in ranked] == [200, 260]


@pytest.mark.xdist_group("two_runs")
def test_ship_refuses_other_methods_and_unfinished_runs(two_runs, tmp_path, capsys):
    output = tmp_path / "shipped.zip"
    mixed = [str(two_runs / "PushGraspGain-v0" / "seed_0"), str(two_runs / "GraspOnly-v0" / "seed_0")]
    with pytest.raises(ValueError, match=r"trained 'GraspOnly-v0', not 'PushGraspGain-v0'"):
        choose_run(mixed)
    unfinished = tmp_path / "unfinished"
    shutil.copytree(two_runs / "PushGraspGain-v0" / "seed_0", unfinished)
    (unfinished / "model.zip").unlink()
    assert main(["ship", str(unfinished), "--output", str(output)]) == 2
    assert f"error: {unfinished} holds no model.zip" in capsys.readouterr().err
    assert main(["ship", str(two_runs / "PushGraspGain-v0" / "seed_0"), "--output", str(tmp_path / "model.bin")]) == 2
    assert "model.bin' must be a .zip path" in capsys.readouterr().err
    assert not output.exists() and not (tmp_path / "run.json").exists()
