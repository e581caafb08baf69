"""Time per training iteration at a profile: greedy action (full Q inference), env step, one train step.

An iteration is what ``PushGraspDQN.learn`` does per action after the warm-up: choose an action,
step the env, store the transition and take one gradient step on a batch from the replay buffer.
The greedy choice is timed, the worst case: with probability epsilon an exploring step skips it.
The replay buffer holds ``--buffered`` transitions first (default 1500, the middle of a 3000-action
run), so the train steps' target cache (one next-state value per frame and target network) is hit
about as often as in a run; the script prints the share it served, and a whole run's share from a
simulation of the sampling.

Run: ``python benchmarks/bench_iteration.py --profile fast`` or ``--profile paper`` (each takes the
config entry of ``zoo_configs/pushgrasp_dqn_<profile>.yml``; ImageNet weights are not loaded, which
changes no timing). ``--device cuda`` times a GPU. Prints the median of each part and of the total.
``--glibc-malloc`` times it with glibc's malloc at its defaults (the commands call ``keep_heap()``);
``perf stat -e page-faults`` in front counts what that costs.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import torch
from common import Clock  # the scripts sit side by side in benchmarks/


def build_model(profile: str, device: str, precision: str | None, seed: int = 0, env_process: bool = False,
                **overrides: object) -> object:
    """PushGraspDQN for PushGrasp-v0 with the profile's config entry (no ImageNet weights: same timing);
    ``env_process``: the env in a ``SubprocVecEnv`` worker, so ``PushGraspDQN`` overlaps its step."""
    from functools import partial

    from stable_baselines3.common.vec_env import SubprocVecEnv

    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.experiments.config import default_config_path, load_config
    from sb3_pushgrasp.experiments.train import make_env

    config = load_config(default_config_path(profile), "PushGrasp-v0")
    policy_kwargs = {**config.policy_kwargs, "pretrained": False, **({"precision": precision} if precision else {})}
    make = partial(make_env, "PushGrasp-v0", config.env_kwargs, seed=seed)
    env = SubprocVecEnv([make]) if env_process else make()
    return PushGraspDQN(config.policy, env, seed=seed, policy_kwargs=policy_kwargs, device=device,
                        **{**config.algorithm_kwargs, **overrides})


def bench_learn(profile: str, steps: int, device: str, precision: str | None, seed: int = 0,
                env_process: bool = False, buffered: int = 1500) -> tuple[float, int, int]:
    """Seconds per step of ``model.learn(steps)`` after 5 warm-up steps and ``buffered``
    transitions added to the replay buffer (a run's middle, where few targets are cached): every
    step chooses (greedy or exploring, as in a run), steps the env, stores and trains once.
    ``env_process``: the env steps in a worker process while the next batch's targets are computed.
    Also returns the next-state values computed, and how many of them while the env stepped."""
    from stable_baselines3.common.logger import configure

    model = build_model(profile, device, precision, seed, env_process, learning_starts=4)
    model.set_logger(configure(None, []))
    model.learn(5)  # starts the worker, picks kernels, sets the last observation
    prefill(model, model._last_obs, buffered, seed)  # type: ignore[attr-defined]
    clock = Clock(device)
    model.learn(steps, reset_num_timesteps=False)
    seconds = clock.split() / steps
    model.get_env().close()
    return seconds, model.target_values_computed, model.target_values_prefetched


def bench_iteration(profile: str, iterations: int, warmup: int, device: str, buffered: int,
                    precision: str | None = None, seed: int = 0) -> dict[str, float]:
    """Median seconds of ``choose``, ``env_step``, ``train_step`` and ``iteration`` over ``iterations``,
    with ``buffered`` transitions in the replay buffer first; and ``reused``, the share of next-state
    values the train steps took from the target cache."""
    from stable_baselines3.common.logger import configure

    model = build_model(profile, device, precision, seed)
    model.set_logger(configure(None, []))
    env = model.get_env()
    obs = env.reset()
    prefill(model, obs, buffered, seed)
    batch_size = int(model.batch_size)  # type: ignore[attr-defined]
    times: dict[str, list[float]] = {"choose": [], "env_step": [], "train_step": [], "iteration": []}
    for step in range(warmup + iterations):
        clock = Clock(device)
        action, _ = model.predict(obs, deterministic=True)
        choose = clock.split()
        new_obs, rewards, dones, infos = env.step(action)
        env_step = clock.split()
        model.replay_buffer.add(obs, new_obs, action.reshape(1, 1), rewards, dones, infos)
        if model.replay_buffer.size() >= batch_size:
            model.train(gradient_steps=1, batch_size=batch_size)
        train_step = clock.split()  # the add and the train step (nothing to train before a batch fits)
        obs = new_obs  # the VecEnv resets itself at the end of an episode
        if step >= warmup:
            for key, seconds in (("choose", choose), ("env_step", env_step), ("train_step", train_step),
                                 ("iteration", choose + env_step + train_step)):
                times[key].append(seconds)
    env.close()
    result = {key: statistics.median(values) for key, values in times.items()}
    reused = getattr(model, "target_values_reused", 0)  # 0 for code before the target cache
    looked_up = getattr(model, "target_values_computed", 0) + reused
    return {**result, "reused": reused / looked_up if looked_up else 0.0}


def prefill(model: object, obs: dict[str, np.ndarray], transitions: int, seed: int) -> None:
    """Add ``transitions`` steps to the replay buffer, each with its own next-observation frame (the
    reset observation again), so train steps sample from a buffer the size of a run's middle."""
    rng = np.random.default_rng(seed)
    buffer = model.replay_buffer  # type: ignore[attr-defined]
    for _ in range(transitions):
        action = rng.integers(model.action_space.n, size=(1, 1))  # type: ignore[attr-defined]
        buffer.add(obs, {key: value.copy() for key, value in obs.items()}, action, rng.uniform(-1, 1, 1),
                   np.zeros(1), [{}])


def simulated_reuse(timesteps: int, learning_starts: int, buffer_size: int, batch_size: int, period: int,
                    seed: int = 0) -> float:
    """Share of next-state values a whole run takes from the target cache: uniform sampling of
    ``batch_size`` transitions per step from a buffer growing by one a step, the cache emptied
    every ``period`` steps (a target update)."""
    rng = np.random.default_rng(seed)
    seen: set[int] = set()
    reused = looked_up = 0
    for step in range(learning_starts, timesteps):
        if step % period == 0:
            seen.clear()
        stored = min(step + 1, buffer_size)
        for index in rng.integers(0, stored, size=batch_size).tolist():
            frame = step - stored + 1 + index  # ids grow with the step; the oldest are dropped
            reused += frame in seen
            looked_up += 1
            seen.add(frame)
    return reused / looked_up


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", choices=["paper", "fast"], default="fast")
    parser.add_argument("--iterations", type=int, default=10, help="timed iterations (default: 10)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed iterations first (default: 3)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--buffered", type=int, default=1500,
                        help="transitions in the replay buffer before timing (default: 1500, a 3000-action run's middle)")
    parser.add_argument("--precision", choices=["fp32", "bf16"], help="override the config's precision")
    parser.add_argument("--learn-steps", type=int, default=0,
                        help="also time model.learn of this many steps after --buffered transitions (default: 0)")
    parser.add_argument("--env-process", action="store_true",
                        help="with --learn-steps: time it also with the env in a worker process (the overlapped step)")
    parser.add_argument("--glibc-malloc", action="store_true",
                        help="leave glibc's malloc at its defaults (the commands set keep_heap(): freed memory stays mapped)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    from sb3_pushgrasp.allocator import keep_heap

    heap = "glibc defaults" if args.glibc_malloc else ("heap kept" if keep_heap() else "keep_heap unavailable")
    device = torch.cuda.get_device_name() if args.device.startswith("cuda") else f"CPU, {args.threads} threads, {heap}"
    precision = args.precision or "the config's precision"
    result = bench_iteration(args.profile, args.iterations, args.warmup, args.device, args.buffered, args.precision)
    reused = result.pop("reused")
    print(f"{args.profile} profile on {device}, {precision}, median of {args.iterations} greedy iterations with "
          f"{args.buffered} transitions buffered: " + ", ".join(f"{key} {seconds:.3f} s" for key, seconds in result.items())
          + f"; next-state values from the target cache: {reused:.0%}", flush=True)
    for env_process in (False, True) if args.env_process else (False,):
        if not args.learn_steps:
            break
        seconds, computed, prefetched = bench_learn(args.profile, args.learn_steps, args.device, args.precision,
                                                    env_process=env_process, buffered=args.buffered)
        where = "env in a worker process, step overlapped" if env_process else "env in this process"
        print(f"{args.profile} profile on {device}, {precision}, {where}, {args.buffered} transitions buffered: "
              f"model.learn of {args.learn_steps} steps in {seconds * args.learn_steps:.1f} s, {seconds:.3f} s per step "
              f"({computed} next-state values "
              f"computed, {prefetched} of them while the env stepped)", flush=True)
    from sb3_pushgrasp.experiments.config import default_config_path, load_config

    kwargs = load_config(default_config_path(args.profile), "PushGrasp-v0").algorithm_kwargs
    whole_run = simulated_reuse(3000, int(kwargs["learning_starts"]), int(kwargs["buffer_size"]),
                                int(kwargs["batch_size"]), int(kwargs["target_update_interval"]))
    print(f"over a whole 3000-action run with this config, the cache would serve {whole_run:.0%} of next-state values")


if __name__ == "__main__":
    main()
