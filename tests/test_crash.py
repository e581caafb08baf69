"""A crash at any moment costs at most one checkpoint interval (issue 47): kill -9 at chosen points
of a tiny run, inside every file write of a checkpoint included (``crash.py``), and every file of a
checkpoint truncated, emptied, deleted or corrupted in turn. Each run resumes from the newest
complete checkpoint and logs exactly the rows of an uninterrupted run, or stops with a clear error."""

from __future__ import annotations

import os
import shutil
import signal
import time
from pathlib import Path

import pytest

from sb3_pushgrasp import PushGraspDQN
from sb3_pushgrasp.cli import main
from sb3_pushgrasp.experiments.checkpoint_files import latest_checkpoint
from crash import VARIABLE
from toolkit_helpers import TINY_ENTRY, monitor_rows, read_csv, tiny_config

SHORT_EPISODES = {**TINY_ENTRY["env_kwargs"], "max_steps": 5}  # an episode ends in every 5 actions


@pytest.fixture
def one_thread():
    """One torch thread in this process and the children it forks (values agree bit for bit)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def crash_config(tmp_path) -> str:
    return tiny_config(tmp_path, callback="crash.CrashWhere", env_kwargs=SHORT_EPISODES)


def train_killed(config: str, run: Path, args: list[str], crash: str, resume: bool) -> None:
    """``sb3-pushgrasp train`` in a forked child of this process (everything imported already) that
    kills itself with SIGKILL at ``crash`` (``crash.py``); waits a bounded time for it to die."""
    command = ["train", "--config", config, "--log-dir", str(run), *args, "--progress-seconds", "1000",
               *(["--resume"] if resume else [])]
    child = os.fork()
    if child == 0:  # the child: never returns into pytest
        code = 70
        try:
            os.environ[VARIABLE] = crash
            code = main(command)
        finally:
            os._exit(code)
    for _ in range(3000):  # at most 300 s
        pid, status = os.waitpid(child, os.WNOHANG)
        if pid:
            break
        time.sleep(0.1)
    else:
        os.kill(child, signal.SIGKILL)
        os.waitpid(child, 0)
        raise AssertionError(f"the run to be killed at {crash} did not end in 300 s")
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL, f"not killed at {crash}: {status}"


def assert_same_run(run: Path, whole: Path, steps: int) -> None:
    rows = read_csv(run / "actions.csv")
    assert [int(r["step"]) for r in rows] == list(range(1, steps + 1))  # no gap, no repeat
    assert rows == read_csv(whole / "actions.csv")  # action for action the uninterrupted run
    assert monitor_rows(run / "monitor.csv") == monitor_rows(whole / "monitor.csv")
    assert PushGraspDQN.load(run / "model.zip").num_timesteps == steps


# (where the run dies, the checkpoint the next start resumes from)
INSIDE_A_CHECKPOINT = [
    ("mid_write:model_8_steps.zip", 4),
    ("mid_write:model_replay_buffer_8_steps.pkl", 4),
    ("mid_write:state_8_steps.pkl", 4),
    ("before_publish:model_8_steps.zip", 4),  # every file written as .partial, none renamed
    ("before_publish:model_replay_buffer_8_steps.pkl", 4),  # the model renamed, the rest not
    ("before_write:manifest_8_steps.json", 4),  # every file in place, no manifest
    ("mid_write:manifest_8_steps.json", 4),
    ("before_prune:", 8),  # complete; the older buffer not yet pruned
]

AROUND_CHECKPOINTS = [  # in the order a resume writes: monitor.csv, actions.csv, run.json
    ("step:14", 8),  # between two checkpoints
    ("mid_write:monitor.csv", 8),  # the resume cutting monitor.csv back to step 8 (an episode ended in 9..14)
    ("mid_write:actions.csv", 8),  # ... and actions.csv
    ("mid_write:run.json", 8),  # ... and rewriting run.json
    ("mid_write:model.zip", 16),  # the final model; step 20 is no checkpoint: 17..20 again
]


@pytest.mark.parametrize(("first", "crashes", "steps", "every", "keep"), [
    ("step:6", INSIDE_A_CHECKPOINT, 12, 4, 1),  # the first kill leaves step 4 to resume from
    (None, AROUND_CHECKPOINTS, 20, 8, 2),
], ids=["inside_a_checkpoint_write", "between_checkpoints_and_other_writes"])
def test_killed_anywhere_a_run_resumes_from_the_newest_complete_checkpoint(tmp_path, one_thread, first, crashes,
                                                                            steps, every, keep, capsys):
    config = crash_config(tmp_path)
    args = ["--timesteps", str(steps), "--checkpoint-every", str(every), "--keep-buffers", str(keep)]
    whole, run = tmp_path / "whole", tmp_path / "run"
    assert main(["train", "--config", config, "--log-dir", str(whole), *args]) == 0
    if first is not None:
        train_killed(config, run, args, first, resume=False)
    for index, (crash, resumes_from) in enumerate(crashes):
        train_killed(config, run, args, crash, resume=index > 0 or first is not None)
        assert latest_checkpoint(run)[0] == resumes_from, crash
        assert (run / "run.json").exists() and read_csv(run / "actions.csv")  # whole files, never half of one
    capsys.readouterr()
    assert main(["train", "--config", config, "--log-dir", str(run), *args, "--resume"]) == 0
    printed = capsys.readouterr().out
    assert f"resumed from step {crashes[-1][1]}" in printed
    assert ("removed 1 unfinished file" in printed) == crashes[-1][0].startswith("mid_write")
    assert_same_run(run, whole, steps)
    assert not list((run / "checkpoints").glob("*.partial")) and not list(run.glob("*.partial"))


# -- damaged files ------------------------------------------------------------------------------
def truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def empty(path: Path) -> None:
    path.write_bytes(b"")


def delete(path: Path) -> None:
    path.unlink()


def corrupt(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


DAMAGES = {"truncated": truncate, "emptied": empty, "deleted": delete, "corrupted": corrupt}
FILES = {"model": "model_6_steps.zip", "replay_buffer": "model_replay_buffer_6_steps.pkl",
         "state": "state_6_steps.pkl", "manifest": "manifest_6_steps.json"}
DAMAGE_ARGS = ["--timesteps", "8", "--checkpoint-every", "3"]  # checkpoints at 3 and 6, two buffers kept


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A finished tiny run with checkpoints at steps 3 and 6: its logs are what a resume must write again."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        folder = tmp_path_factory.mktemp("finished")
        config = tiny_config(folder, env_kwargs=SHORT_EPISODES)
        assert main(["train", "--config", config, "--log-dir", str(folder / "run"), *DAMAGE_ARGS]) == 0
    finally:
        torch.set_num_threads(threads)
    return config, folder / "run"


@pytest.mark.parametrize("damage", DAMAGES)
@pytest.mark.parametrize("role", FILES)
def test_a_damaged_checkpoint_file_is_skipped_for_the_one_before(tmp_path, finished_run, one_thread, role, damage,
                                                                  capsys):
    config, finished = finished_run
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    DAMAGES[damage](run / "checkpoints" / FILES[role])
    capsys.readouterr()
    assert main(["train", "--config", config, "--log-dir", str(run), *DAMAGE_ARGS, "--resume"]) == 0
    printed = capsys.readouterr().out
    assert f"skipping the checkpoint of step 6: {FILES[role]}" in printed and "resumed from step 3" in printed
    assert_same_run(run, finished, 8)
    kept = {p.name for p in next((run / "checkpoints").glob("set_aside_*")).iterdir()}
    assert kept == {name for name in FILES.values() if name != FILES[role] or damage != "deleted"}


def test_nothing_complete_to_resume_from_is_a_clear_error(tmp_path, finished_run, capsys):
    config, finished = finished_run
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    corrupt(run / "checkpoints" / "model_6_steps.zip")
    truncate(run / "checkpoints" / "state_3_steps.pkl")
    rows = read_csv(run / "actions.csv")
    capsys.readouterr()
    assert main(["train", "--config", config, "--log-dir", str(run), *DAMAGE_ARGS, "--resume"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "Traceback" not in error
    assert "model_6_steps.zip differs from its manifest" in error and "state_3_steps.pkl has" in error
    assert "train again without --resume" in error
    assert read_csv(run / "actions.csv") == rows  # nothing touched


# -- a full disk ----------------------------------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    """A 48 MiB tmpfs of its own, so the disk can really fill up (mounting needs root, as CI has)."""
    import subprocess

    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48m", "tmpfs", str(disk)], capture_output=True,
                             text=True, timeout=60)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {mounted.stderr.strip()}")
    try:
        yield disk
    finally:  # a file still open in it (a failed test) must not keep it mounted: lazily then
        if subprocess.run(["umount", str(disk)], capture_output=True, timeout=60).returncode != 0:
            subprocess.run(["umount", "-l", str(disk)], check=True, timeout=60)


def test_a_full_disk_stops_the_run_with_the_last_checkpoint_intact(tmp_path, small_disk, one_thread, monkeypatch,
                                                                   capsys):
    config = crash_config(tmp_path)
    args = ["--timesteps", "12", "--checkpoint-every", "4"]
    whole, run = tmp_path / "whole", small_disk / "run"
    assert main(["train", "--config", config, "--log-dir", str(whole), *args]) == 0
    monkeypatch.setenv(VARIABLE, f"fill_disk:6:{small_disk}")  # after step 6: the checkpoint of step 8 cannot fit
    capsys.readouterr()
    assert main(["train", "--config", config, "--log-dir", str(run), *args]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "could not write the checkpoint of step 8" in error
    assert "No space left on device" in error and "Earlier checkpoints are intact" in error
    assert latest_checkpoint(run)[0] == 4 and not list((run / "checkpoints").glob("*.partial"))
    assert not (run / "checkpoints" / "manifest_8_steps.json").exists()
    (small_disk / "filler.bin").unlink()  # space freed: the same command with --resume goes on
    monkeypatch.delenv(VARIABLE)
    assert main(["train", "--config", config, "--log-dir", str(run), *args, "--resume"]) == 0
    assert_same_run(run, whole, 12)


# -- bad files given to the other commands -------------------------------------------------------------
def test_cut_short_or_foreign_model_files_get_a_clear_error_everywhere(tmp_path, finished_run, capsys):
    import zipfile

    _, finished = finished_run
    folder = tmp_path / "bad"
    folder.mkdir()
    shutil.copy(finished / "run.json", folder / "run.json")  # the env comes from it: only the model is bad
    shutil.copy(finished / "actions.csv", folder / "actions.csv")
    model = folder / "model.zip"
    makers = {
        "cut short": lambda: model.write_bytes((finished / "model.zip").read_bytes()[:5000]),
        "a zip of something else": lambda: zipfile.ZipFile(model, "w").writestr("notes.txt", "not a model"),
        "not a zip": lambda: model.write_text("hello"),
    }
    commands = {
        "evaluate": ["evaluate", "--model", str(model), "--episodes", "1", "--output", str(tmp_path / "e.json")],
        "visualize": ["visualize", "--model", str(model), "--output", str(tmp_path / "q.png")],
        "record": ["record", "--model", str(model), "--output", str(tmp_path / "e.mp4"), "--max-actions", "1"],
        "generalization": ["generalization", "--model", str(model), "--appearances", "1"],
        "ship": ["ship", str(folder), "--output", str(tmp_path / "shipped" / "model.zip")],
    }
    for kind, make in makers.items():
        make()
        with pytest.raises(ValueError, match=r"model file .*model\.zip.* could not be loaded as a PushGraspDQN"):
            PushGraspDQN.load(model)
        for name, command in commands.items():
            capsys.readouterr()
            assert main(command) == 2, (kind, name)
            error = capsys.readouterr().err
            assert error.count("\n") == 1 and str(model) in error and "Traceback" not in error, (kind, name, error)
    assert not (tmp_path / "shipped" / "model.zip").exists()  # nothing shipped


def test_unreadable_run_json_and_an_old_replay_buffer(tmp_path, finished_run, one_thread, capsys):
    import pickle

    config, finished = finished_run
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    (run / "run.json").write_text('{"env_id": "PushGrasp-v0", "prof')  # cut short
    capsys.readouterr()
    assert main(["evaluate", "--model", str(run / "model.zip"), "--episodes", "1"]) == 2
    assert "run.json' could not be read as JSON" in capsys.readouterr().err
    # A resume rewrites run.json from its config, keeping the damaged one aside.
    assert main(["train", "--config", config, "--log-dir", str(run), *DAMAGE_ARGS, "--resume"]) == 0
    assert "kept as run.json.damaged" in capsys.readouterr().out
    assert (run / "run.json.damaged").exists() and json_object(run / "run.json")["seed"] == 0
    assert_same_run(run, finished, 8)
    # A replay buffer pickled by a version without the arrays this one reads, in a checkpoint made
    # before manifests (so nothing else rules it out): a clear error naming the file.
    folder = run / "checkpoints"
    buffer = pickle.loads((folder / "model_replay_buffer_6_steps.pkl").read_bytes())
    del buffer.__dict__["obs_ids"]
    (folder / "model_replay_buffer_6_steps.pkl").write_bytes(pickle.dumps(buffer))
    for manifest in folder.glob("manifest_*_steps.json"):
        manifest.unlink()
    assert main(["train", "--config", config, "--log-dir", str(run), *DAMAGE_ARGS, "--resume"]) == 2
    error = capsys.readouterr().err
    assert "model_replay_buffer_6_steps.pkl' could not be loaded" in error and "lacks obs_ids" in error


def json_object(path: Path) -> dict:
    import json

    return json.loads(path.read_text())


def test_model_and_buffer_saves_keep_the_earlier_file_when_the_disk_is_full(finished_run, small_disk):
    """PushGraspDQN.save and save_replay_buffer (what SB3's and RL-Zoo's CheckpointCallback call) write
    atomically: on a full disk the earlier file stays whole and no partial file is left."""
    from crash import fill_disk

    _, finished = finished_run
    model = PushGraspDQN.load(finished / "model.zip")
    model.save(small_disk / "model")  # no suffix: SB3's names, model.zip and buffer.pkl
    model.save_replay_buffer(small_disk / "buffer")
    saved = {name: (small_disk / name).read_bytes() for name in ("model.zip", "buffer.pkl")}
    assert saved["model.zip"][:2] == b"PK" and PushGraspDQN.load(small_disk / "model.zip").num_timesteps == 8
    fill_disk(str(small_disk))
    (small_disk / "filler2.bin").write_bytes(bytes(int(os.statvfs(small_disk).f_bavail * os.statvfs(small_disk).f_frsize)))
    with pytest.raises(OSError):
        model.save(small_disk / "model.zip")
    with pytest.raises(OSError):
        model.save_replay_buffer(small_disk / "buffer.pkl")
    assert {name: (small_disk / name).read_bytes() for name in saved} == saved
    assert not list(small_disk.glob("*.partial"))
