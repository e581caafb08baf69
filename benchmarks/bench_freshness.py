"""How long an inference copy takes to see that its network is unchanged (issue 27).

Every eval-mode forward asks the copy of each FCN whether the network's weights changed.
``by_value`` (the online network, and any network under plain SB3) compares every weight and
buffer with a snapshot; ``on_notice`` (``PushGraspDQN``'s target network) compares storage
addresses and autograd version counters, and relies on a notice after each target update.
``python benchmarks/bench_freshness.py [--backbone densenet121] [--repeats 50]``: median seconds
of one check of an unchanged FCN, per mode, on 2 torch threads.
"""

from __future__ import annotations

import argparse

import torch
from common import median_seconds  # the scripts sit side by side in benchmarks/

from sb3_pushgrasp.policies.backbones import BACKBONES
from sb3_pushgrasp.policies.fcn import PrimitiveFCN
from sb3_pushgrasp.policies.inference import REFRESH_MODES, InferenceCopy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backbone", default="densenet121", choices=BACKBONES)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    torch.set_num_threads(2)
    fcn = PrimitiveFCN(args.backbone, False, 2).eval()
    for mode in REFRESH_MODES:
        copy = InferenceCopy(torch.float32, channels_last=False, refresh=mode)
        copy.get(fcn)  # built once
        seconds = median_seconds(lambda copy=copy: copy.get(fcn), args.repeats)
        print(f"{args.backbone} FCN, refresh={mode}: {seconds * 1000:.2f} ms per freshness check "
              f"(median of {args.repeats}; builds {copy.builds})")


if __name__ == "__main__":
    main()
