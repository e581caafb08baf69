"""Full Q inference of this tree against an earlier commit's, in back-to-back pairs in one process.

This CPU's speed drifts by up to 3x within minutes, so runs of two checkouts one after the other
cannot show a change of 10 %. This script takes the ``sb3_pushgrasp`` package of ``--against``
(``git archive``), renames it ``sb3_pushgrasp_against`` in a temporary folder, builds the
profile's Q-network from both with the same weights, checks the Q maps are the same bits (or
prints how far apart), and times one full inference of one observation with each, alternating
(each goes first in every other pair: ``common.paired_times``).
Run: ``python benchmarks/pair_inference.py --against 222ab82 [--profile fast] [--threads 1]
[--pairs 20]`` from the repository (the paper profile takes minutes per pair).
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import tempfile
from functools import partial
from pathlib import Path

import numpy as np
import torch
from common import RENAMED, export_package, paired_times  # the scripts sit side by side in benchmarks/
from gymnasium import spaces


def build(package: str, profile_name: str) -> torch.nn.Module:
    profiles = importlib.import_module(f"{package}.profiles")
    q_network = importlib.import_module(f"{package}.policies.q_network")
    profile = profiles.PROFILES[profile_name]
    size, rotations = profile.heightmap_size, profile.policy_kwargs["num_rotations"]
    observation = spaces.Dict({"color": spaces.Box(0, 255, (3, size, size), np.uint8),
                               "height": spaces.Box(0.0, 0.3, (1, size, size), np.float32)})
    return q_network.PushGraspQNetwork(observation, spaces.Discrete(2 * rotations * size * size),
                                       **profile.policy_kwargs).eval()


def full_value(net: torch.nn.Module, obs: dict[str, torch.Tensor]) -> float:
    """``max_a Q(obs, a)`` over every primitive, rotation and pixel: one full inference."""
    return float(net(obs).max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", required=True, help="a commit, branch or tag")
    parser.add_argument("--profile", choices=["fast", "paper"], default="fast")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--pairs", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as folder:
        export_package(args.against, Path(folder))
        sys.path.insert(0, folder)
        torch.manual_seed(0)
        nets = {"this tree": build("sb3_pushgrasp", args.profile), args.against: build(RENAMED, args.profile)}
        nets[args.against].load_state_dict(nets["this tree"].state_dict())
        size = nets["this tree"].size
        rng = np.random.default_rng(0)
        obs = {"color": torch.as_tensor(rng.integers(0, 256, (1, 3, size, size), dtype=np.uint8)),
               "height": torch.as_tensor(rng.uniform(0.0, 0.06, (1, 1, size, size)).astype(np.float32))}
        with torch.inference_mode():
            ours, theirs = (net(obs) for net in nets.values())
            gap = (ours.float() - theirs.float()).abs().max().item()
            print(f"Q maps: {'the same bits' if torch.equal(ours, theirs) else f'differ by up to {gap:.3g}'}")
            times = paired_times({name: partial(full_value, net, obs) for name, net in nets.items()}, args.pairs)
    ratios = sorted(old / new for new, old in zip(times["this tree"], times[args.against], strict=True))
    print(f"{args.profile} full inference, {args.threads} thread(s): "
          + ", ".join(f"{name} {statistics.median(seconds) * 1e3:.1f} ms" for name, seconds in times.items())
          + f"; speed-up {statistics.median(ratios):.3f}x (median of {args.pairs} pairs, {ratios[0]:.2f}-{ratios[-1]:.2f}x)")


if __name__ == "__main__":
    main()
