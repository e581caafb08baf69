"""A whole training run, timed as a user runs it, and where its time goes (issue 48).

Runs the code path of ``sb3-pushgrasp train`` (:func:`~sb3_pushgrasp.experiments.train.train`,
its config entry, its callbacks, checkpoints and logs) for ``--actions`` actions of ``--env``
(default: the main job, ``PushGraspGain-v0`` at the ``auto`` profile) into a fresh folder, and
splits the wall time of each action into: choosing it (``_sample_action``: the greedy Q maps or
an exploring draw), the env's step (``step_wait``; with ``--env-process`` the wait for the worker,
after the next batch's target values computed meanwhile, timed apart), the train step (``train``: gradient step and
target values), checkpoints and the rest (callbacks, logging, the replay buffer's ``add``).
Prints the split for the actions after ``learning_starts`` (the warm-up only explores) and that
rate scaled to ``--scale-to`` actions (default 3000, a run's length): a share of the run, scaled,
since later actions meet a fuller replay buffer and fewer cached target values.

    .venv/bin/python benchmarks/bench_run.py --env-process                 # the main job
    .venv/bin/python benchmarks/bench_run.py --env PushGrasp-v0 --env-process
    .venv/bin/python benchmarks/bench_run.py --env-process --next-values acted   # VPG's stored labels
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from sb3_pushgrasp.allocator import keep_heap
from sb3_pushgrasp.dqn import PushGraspDQN
from sb3_pushgrasp.envs.registration import METHOD_ENV_ID
from sb3_pushgrasp.experiments.checkpoints import RunCheckpoints
from sb3_pushgrasp.experiments.config import default_config_path, load_config
from sb3_pushgrasp.experiments.train import resolve_profile, train

PARTS = ("choose", "env step", "targets during the env step", "gradient step during the env step", "train step",
         "checkpoint")


class Timers:
    """Wall seconds per part and per action, from wrapped methods; ``action_ends`` marks each action."""

    def __init__(self) -> None:
        self.per_action: list[dict[str, float]] = []
        self.current: dict[str, float] = defaultdict(float)
        self.starts: list[float] = [time.perf_counter()]

    def wrap(self, owner: Any, name: str, part: str) -> None:
        original: Callable[..., Any] = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.current[part] += time.perf_counter() - start

        setattr(owner, name, timed)

    def action_ends(self) -> None:
        now = time.perf_counter()
        self.current["total"] = now - self.starts[-1]
        self.per_action.append(dict(self.current))
        self.current = defaultdict(float)
        self.starts.append(now)


def algorithm_overrides(args: argparse.Namespace) -> dict[str, Any]:
    overrides: dict[str, Any] = {} if args.next_values == "config" else {"next_values": args.next_values}
    return {**overrides, "overlap_env_step": False} if args.no_overlap else overrides


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=METHOD_ENV_ID)
    parser.add_argument("--profile", default="auto")
    parser.add_argument("--actions", type=int, default=300)
    parser.add_argument("--scale-to", type=int, default=3000)
    parser.add_argument("--env-process", action="store_true", help="as the README's main command runs it")
    parser.add_argument("--next-values", choices=("config", "target", "acted"), default="config",
                        help="PushGraspDQN's next_values (default: the config's)")
    parser.add_argument("--no-overlap", action="store_true", help="overlap_env_step=False: nothing done while the env steps")
    args = parser.parse_args()
    keep_heap()  # as the commands do
    profile = resolve_profile(args.profile)
    warm_up = int(load_config(default_config_path(profile), args.env).algorithm_kwargs.get("learning_starts", 100))
    timers = Timers()
    timers.wrap(PushGraspDQN, "_sample_action", "choose")
    timers.wrap(PushGraspDQN, "train", "train step")
    timers.wrap(DummyVecEnv, "step_wait", "env step")
    timers.wrap(SubprocVecEnv, "step_wait", "env step")
    timers.wrap(PushGraspDQN, "_prefetch_next_batch", "targets during the env step")
    timers.wrap(PushGraspDQN, "_step_beside_env", "gradient step during the env step")
    timers.wrap(RunCheckpoints, "save", "checkpoint")
    on_step = RunCheckpoints._on_step  # the last callback of each action: the action ends there

    def step_and_mark(self: RunCheckpoints) -> bool:
        result = on_step(self)
        timers.action_ends()
        return result

    RunCheckpoints._on_step = step_and_mark  # type: ignore[method-assign]
    folder = tempfile.mkdtemp(prefix="bench_run_")
    start = time.perf_counter()
    try:
        train(args.env, profile=profile, timesteps=args.actions, log_dir=folder, env_process=args.env_process,
              progress_seconds=None, verbose=0,
              algorithm_overrides=algorithm_overrides(args))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    wall = time.perf_counter() - start
    measured = timers.per_action[warm_up:]
    seconds = sum(a["total"] for a in measured) / len(measured)
    print(f"{args.env}, {profile} profile{', env in a worker process' if args.env_process else ''}, "
          f"next_values {args.next_values}{', no overlap' if args.no_overlap else ''}: "
          f"{args.actions} actions in {wall:.0f} s of wall time (start-up and model.zip included)")
    print(f"actions {warm_up + 1}..{args.actions} (after the warm-up): {seconds:.3f} s an action, "
          f"{args.scale_to} actions at that rate: {args.scale_to * seconds / 60:.1f} min")
    for part in PARTS:
        share = sum(a.get(part, 0.0) for a in measured) / len(measured)
        print(f"  {part:<28} {share:.3f} s an action ({share / seconds:.0%})")
    rest = seconds - sum(sum(a.get(part, 0.0) for a in measured) / len(measured) for part in PARTS)
    print(f"  {'rest':<28} {rest:.3f} s an action ({rest / seconds:.0%}): callbacks, logs, replay buffer")


if __name__ == "__main__":
    main()
