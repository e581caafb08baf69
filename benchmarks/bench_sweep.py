"""A 2 x 2 sweep on a local Ray against the same four runs one after another.

Run: ``python benchmarks/bench_sweep.py --timesteps 200`` (fast profile; minutes on a 2-core CPU).
Ray: two runs at a time, one core (one torch thread) each; one after another: each run alone with
two torch threads, as ``sb3-pushgrasp train`` runs. Evaluation (``--episodes`` per run) is timed
separately from training for the sequential runs and inside each Ray task.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile

from common import Clock  # the scripts sit side by side in benchmarks/

METHODS = ("PushGrasp-v0", "GraspOnly-v0")
SEEDS = (0, 1)


def sequential(folder: str, timesteps: int, episodes: int) -> tuple[float, float]:
    import torch

    from sb3_pushgrasp.experiments.evaluate import evaluate
    from sb3_pushgrasp.experiments.train import train

    torch.set_num_threads(2)
    trained = evaluated = 0.0
    for env_id in METHODS:
        for seed in SEEDS:
            run = os.path.join(folder, env_id, f"seed_{seed}")
            clock = Clock()
            result = train(env_id, None, "fast", timesteps, seed, run, progress_seconds=None, verbose=0)
            trained += clock.split()
            evaluate(result.model_path, env_id, "random", episodes, seed, os.path.join(run, "evaluation_random.json"))
            evaluated += clock.split()
    return trained, evaluated


def on_ray(folder: str, timesteps: int, episodes: int) -> float:
    from sb3_pushgrasp.experiments.sweep import sweep

    clock = Clock()
    summary = sweep(METHODS, SEEDS, folder, timesteps, "fast", episodes=episodes, cpus_per_run=1, num_cpus=2,
                    progress_seconds=60)
    if summary["failed"]:
        raise RuntimeError(f"runs failed: {summary['failed']}")
    return clock.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=200)
    parser.add_argument("--episodes", type=int, default=5)
    args = parser.parse_args()
    folder = tempfile.mkdtemp(prefix="bench-sweep-")
    try:
        ray_seconds = on_ray(os.path.join(folder, "ray"), args.timesteps, args.episodes)
        trained, evaluated = sequential(os.path.join(folder, "sequential"), args.timesteps, args.episodes)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"2 x 2 sweep, {args.timesteps} actions and {args.episodes} evaluation episodes per run, fast profile:")
    print(f"  local Ray, 2 runs at a time, 1 core each: {ray_seconds / 60:.1f} min")
    print(f"  one after another, 2 threads each: {(trained + evaluated) / 60:.1f} min "
          f"(training {trained / 60:.1f} min, evaluation {evaluated / 60:.1f} min)")
    print(f"  speed-up: {(trained + evaluated) / ray_seconds:.2f}x")


if __name__ == "__main__":
    main()
