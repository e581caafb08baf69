"""Training runs that stop and resume: checkpoints, faithful resumes, the env in a worker."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path



from sb3_pushgrasp import PushGraspDQN
from sb3_pushgrasp.cli import main
from toolkit_helpers import TINY_ENTRY, monitor_rows, read_csv, tiny_config


def test_resume_after_interrupt_continues_without_gap_or_duplicate(tmp_path):
    run = tmp_path / "run"
    interrupted = tiny_config(tmp_path, callback="interrupt.InterruptAtFifthStep")
    assert main(["train", "--config", interrupted, "--log-dir", str(run), "--timesteps", "12"]) == 130
    assert (run / "checkpoints" / "model_5_steps.zip").exists() and not (run / "model.zip").exists()
    # run.json names the code that trained the run; a resume under other code is added, not overwritten.
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True)
    record = json.loads((run / "run.json").read_text())
    assert record["code"]["commit"] == head.stdout.strip() and isinstance(record["code"]["dirty"], bool)
    (run / "run.json").write_text(json.dumps({**record, "code": {"commit": "0" * 40, "dirty": False}}))
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "12", "--resume"]) == 0
    steps = [int(r["step"]) for r in read_csv(run / "actions.csv")]
    assert steps == list(range(1, 13))
    assert PushGraspDQN.load(run / "model.zip").num_timesteps == 12
    resumed = json.loads((run / "run.json").read_text())
    assert resumed["code"]["commit"] == "0" * 40 and resumed["resumed_with"] == [record["code"]]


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
    """Old checkpoints: a DictReplayBuffer pickle, no state file and no manifest. They resume, from a fresh scene."""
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
    (folder / "manifest_5_steps.json").unlink()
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


def test_a_new_start_in_a_used_folder_keeps_the_earlier_start_aside(tmp_path, capsys):
    """A run started from step 0 in a folder an earlier start left (here: stopped before its first
    checkpoint, and a finished one with checkpoints, not resumed) logs exactly the rows of a run in a
    clean folder, names its own code in run.json, and keeps what was there in abandoned_<k>/."""
    run, clean = tmp_path / "run", tmp_path / "clean"
    args = ["--timesteps", "6", "--checkpoint-every", "100"]
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "4"]) == 0
    (run / "model.zip").unlink()  # as if killed: no model, no checkpoint
    earlier = read_csv(run / "actions.csv")
    record = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**record, "code": {"commit": "0" * 40, "dirty": False}}))
    capsys.readouterr()
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), *args]) == 0
    assert "is kept in" in capsys.readouterr().out
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(clean), *args]) == 0
    rows = read_csv(run / "actions.csv")
    assert [int(r["step"]) for r in rows] == list(range(1, 7)) and rows[0]["episode"] == "0"
    assert rows == read_csv(clean / "actions.csv")
    assert monitor_rows(run / "monitor.csv") == monitor_rows(clean / "monitor.csv")
    assert read_csv(run / "abandoned_0" / "actions.csv") == earlier and len(earlier) == 4
    assert json.loads((run / "run.json").read_text())["code"] == record["code"]  # this start's code, no resume
    # A finished run with checkpoints, trained again without --resume: its model and checkpoints move
    # aside too, so a later --resume cannot pick up the older run's checkpoint.
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "5",
                 "--checkpoint-every", "2"]) == 0
    assert {p.name for p in (run / "abandoned_1").iterdir()} == {"actions.csv", "monitor.csv", "run.json", "model.zip"}
    assert main(["train", "--config", tiny_config(tmp_path), "--log-dir", str(run), "--timesteps", "3"]) == 0
    assert (run / "abandoned_2" / "checkpoints" / "model_4_steps.zip").exists()
    assert not (run / "checkpoints").exists() and PushGraspDQN.load(run / "model.zip").num_timesteps == 3
