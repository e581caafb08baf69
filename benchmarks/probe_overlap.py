"""Would overlapping the env step with the train step pay? A probe, not a feature.

Times, at the fast profile with the default config: one env step, three single-frame target
values ``max Q(s'; theta-)`` (a batch's rows other than the newest), and both at once, with the
physics in a thread of this process (``--mode thread``) or in a ``SubprocVecEnv`` worker
(``--mode process``). Run: ``python benchmarks/probe_overlap.py --mode thread`` and
``... --mode process --threads 1``. Prints the medians over ``--repeats`` rounds.
"""

from __future__ import annotations

import argparse
import statistics
import threading
from collections.abc import Callable

import torch
from bench_iteration import build_model  # the scripts sit side by side in benchmarks/
from common import paired_times


def probe(mode: str, repeats: int, values: int) -> dict[str, float]:
    """Median seconds of ``env`` (one step), ``targets`` (``values`` next-state values) and
    ``overlapped`` (both at once)."""
    model = build_model("fast", "cpu", None, env_process=mode == "process")
    venv = model.get_env()  # a SubprocVecEnv, or the DummyVecEnv SB3 wraps an env in
    obs = venv.reset()
    frames = [{key: torch.as_tensor(value) for key, value in obs.items()} for _ in range(values)]
    action, _ = model.predict(obs, deterministic=True)

    def targets() -> None:
        with torch.inference_mode():
            for frame in frames:
                model.q_net_target(frame).max()

    def overlapped() -> None:
        if mode == "process":
            venv.step_async(action)
            targets()
            venv.step_wait()
            return
        worker = threading.Thread(target=targets)
        worker.start()
        venv.step(action)
        worker.join()

    parts: dict[str, Callable[[], object]] = {"env": lambda: venv.step(action), "targets": targets,
                                              "overlapped": overlapped}
    times = paired_times(parts, repeats)  # one warm-up call each, then rounds in alternating order
    venv.close()
    return {name: statistics.median(values) for name, values in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=["thread", "process"], default="process")
    parser.add_argument("--threads", type=int, default=2, help="torch threads (default: 2)")
    parser.add_argument("--repeats", type=int, default=8)
    parser.add_argument("--values", type=int, default=3, help="next-state values computed beside the step (default: 3)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    result = probe(args.mode, args.repeats, args.values)
    print(f"env in a {args.mode}, torch {args.threads} threads: env step {result['env']:.3f} s, {args.values} target values "
          f"{result['targets']:.3f} s, one after the other {result['env'] + result['targets']:.3f} s, "
          f"overlapped {result['overlapped']:.3f} s")


if __name__ == "__main__":
    main()
