"""What a checkpoint write costs: SB3's writes straight into place against the atomic checkpoint (issue 47).

The main job's model (``PushGraspGain-v0``, fast profile) with a replay buffer of ``--transitions``
transitions (default 3000, a whole run's) made of real observations of the env's training scenes,
each stored as a run stores it. ``direct``: ``model.save``, ``save_replay_buffer`` and the resume
state pickled into their final names, as SB3's ``CheckpointCallback`` and RL-Zoo write (no flush
to disk). ``atomic``: :func:`~sb3_pushgrasp.experiments.checkpoints.save_checkpoint` (each file
as ``.partial``, flushed to disk, renamed, the manifest of sizes and SHA-256 last), whole, and the
part of it a training run waits for: ``serialise`` (:func:`checkpoint_contents`; ``RunCheckpoints``
writes the bytes on a background thread while training goes on). Median of ``--repeats`` writes
each, alternating, into a folder on the disk the runs use (``--folder``).

``python benchmarks/bench_checkpoint.py [--transitions 3000] [--repeats 5] [--folder runs/bench_checkpoint]``
"""

from __future__ import annotations

import argparse
import os
import pickle
import shutil
import statistics
from pathlib import Path

import numpy as np
from common import Clock  # the scripts sit side by side in benchmarks/

from sb3_pushgrasp.experiments.checkpoint_files import ResumeState, buffer_path, state_path
from sb3_pushgrasp.experiments.checkpoints import capture_rng, checkpoint_contents, save_checkpoint
from sb3_pushgrasp.experiments.config import default_config_path, load_config
from sb3_pushgrasp.experiments.train import _new_model, _training_env

SCENES = 24  # distinct observations the buffer's transitions cycle through


def filled_model(transitions: int, folder: str):
    """The main job's model with ``transitions`` stored transitions of real observations."""
    config = load_config(default_config_path("fast"), "PushGraspGain-v0")
    env = _training_env("PushGraspGain-v0", config.env_kwargs, folder, 0, False, False)
    model = _new_model(config, env, 0, "cpu", 0, folder)
    observations = [env.reset() for _ in range(SCENES)]
    rng = np.random.default_rng(0)
    buffer = model.replay_buffer
    for step in range(transitions):
        obs, nxt = observations[step % SCENES], observations[(step + 1) % SCENES]
        action = rng.integers(model.action_space.n, size=(1, 1))
        buffer.add(obs, nxt, action, np.zeros(1, np.float32), np.array([step % 8 == 7]), [{}])
    model.num_timesteps = transitions
    return model


def write_direct(model, folder: str, state: ResumeState) -> None:
    """SB3's way: every file straight into its final name (``BaseAlgorithm.save``, ``save_to_pkl``),
    nothing flushed to disk."""
    from stable_baselines3 import DQN
    from stable_baselines3.common.save_util import save_to_pkl

    path = Path(folder) / "checkpoints" / f"model_{model.num_timesteps}_steps.zip"
    path.parent.mkdir(parents=True, exist_ok=True)
    DQN.save(model, path)  # SB3's own save, not PushGraspDQN's atomic one
    save_to_pkl(buffer_path(path, state.steps), model.replay_buffer)
    with open(state_path(path, state.steps), "wb") as handle:
        pickle.dump(state, handle)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transitions", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--folder", default=os.path.join("runs", "bench_checkpoint"))
    args = parser.parse_args()
    shutil.rmtree(args.folder, ignore_errors=True)
    model = filled_model(args.transitions, args.folder)
    state = ResumeState(steps=model.num_timesteps, rng=capture_rng(model), metrics=None, monitor_lines=0,
                        episodes=[{"start_state": None, "actions": []}])
    writes = {"direct (SB3, into place)": lambda: write_direct(model, args.folder, state),
              "atomic, whole write": lambda: save_checkpoint(model, args.folder, keep_buffers=2, state=state),
              "atomic, what training waits for (serialise)": lambda: checkpoint_contents(model, state)}
    times: dict[str, list[float]] = {name: [] for name in writes}
    for _ in range(args.repeats):
        for name, write in writes.items():
            shutil.rmtree(os.path.join(args.folder, "checkpoints"), ignore_errors=True)
            clock = Clock()
            write()
            times[name].append(clock.split())
    save_checkpoint(model, args.folder, keep_buffers=2, state=state)
    folder = Path(args.folder) / "checkpoints"
    sizes = {p.name: p.stat().st_size for p in sorted(folder.iterdir())}
    print(f"checkpoint of {args.transitions} transitions: " + ", ".join(f"{k} {v / 1e6:.2f} MB" for k, v in sizes.items()))
    for name, seconds in times.items():
        print(f"{name}: median {statistics.median(seconds):.3f} s per checkpoint "
              f"(min {min(seconds):.3f}, max {max(seconds):.3f}; {args.repeats} writes)")
    shutil.rmtree(args.folder, ignore_errors=True)


if __name__ == "__main__":
    main()
