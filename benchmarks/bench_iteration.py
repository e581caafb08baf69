"""Time per training iteration at a profile: greedy action (full Q inference), env step, one train step.

An iteration is what ``PushGraspDQN.learn`` does per action after the warm-up: choose an action,
step the env, store the transition and take one gradient step on a batch from the replay buffer.
The greedy choice is timed, the worst case: with probability epsilon an exploring step skips it.

Run: ``python benchmarks/bench_iteration.py --profile fast`` or ``--profile paper`` (each takes the
config entry of ``zoo_configs/pushgrasp_dqn_<profile>.yml``; ImageNet weights are not loaded, which
changes no timing). ``--device cuda`` times a GPU. Prints the median of each part and of the total.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch


def bench_iteration(profile: str, iterations: int, warmup: int, device: str, seed: int = 0) -> dict[str, float]:
    """Median seconds of ``choose``, ``env_step``, ``train_step`` and ``iteration`` over ``iterations``."""
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.experiments.config import default_config_path, load_config
    from sb3_pushgrasp.experiments.train import make_env

    config = load_config(default_config_path(profile), "PushGrasp-v0")
    policy_kwargs = {**config.policy_kwargs, "pretrained": False}
    model = PushGraspDQN(config.policy, make_env("PushGrasp-v0", config.env_kwargs, seed=seed), seed=seed,
                         policy_kwargs=policy_kwargs, device=device, **config.algorithm_kwargs)
    model.set_logger(configure(None, []))
    env = model.get_env()
    obs = env.reset()
    batch_size = int(config.algorithm_kwargs["batch_size"])
    times: dict[str, list[float]] = {"choose": [], "env_step": [], "train_step": [], "iteration": []}
    for step in range(warmup + iterations):
        start = time.perf_counter()
        action, _ = model.predict(obs, deterministic=True)
        chosen = time.perf_counter()
        new_obs, rewards, dones, infos = env.step(action)
        stepped = time.perf_counter()
        model.replay_buffer.add(obs, new_obs, action.reshape(1, 1), rewards, dones, infos)
        trained = stepped
        if model.replay_buffer.size() >= batch_size:
            model.train(gradient_steps=1, batch_size=batch_size)
            _synchronize(device)
            trained = time.perf_counter()
        obs = new_obs  # the VecEnv resets itself at the end of an episode
        if step >= warmup:
            for key, seconds in (("choose", chosen - start), ("env_step", stepped - chosen),
                                 ("train_step", trained - stepped), ("iteration", trained - start)):
                times[key].append(seconds)
    env.close()
    return {key: statistics.median(values) for key, values in times.items()}


def _synchronize(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", choices=["paper", "fast"], default="fast")
    parser.add_argument("--iterations", type=int, default=10, help="timed iterations (default: 10)")
    parser.add_argument("--warmup", type=int, default=3, help="untimed iterations first (default: 3)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    result = bench_iteration(args.profile, args.iterations, args.warmup, args.device)
    device = torch.cuda.get_device_name() if args.device.startswith("cuda") else f"CPU, {args.threads} threads"
    print(f"{args.profile} profile on {device}, median of {args.iterations} greedy iterations: "
          + ", ".join(f"{key} {seconds:.3f} s" for key, seconds in result.items()))


if __name__ == "__main__":
    main()
