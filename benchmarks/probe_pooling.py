"""Do oneDNN's poolings pay in an fp32 DenseNet inference copy? Back-to-back pairs in one process.

Builds the paper profile's FCN (DenseNet-121 trunks, input zoom 2) in fp32 NCHW, makes two inference
copies of it, one with its max and average poolings on oneDNN (:class:`OneDNNPooling`, the default)
and one with PyTorch's own, checks they give the same bits, and times one FCN call on a 320 x 320
rotated canvas (one rotation of a paper-profile inference) with each, alternating.
Run: ``python benchmarks/probe_pooling.py [--pairs 6] [--threads 2]``.
"""

from __future__ import annotations

import argparse
import statistics
from functools import partial
from unittest import mock

import torch
from common import paired_times  # the scripts sit side by side in benchmarks/

from sb3_pushgrasp.policies import inference
from sb3_pushgrasp.policies.fcn import PrimitiveFCN


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=6)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--canvas", type=int, default=320, help="rotated canvas side, pixels (paper: 320)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    fcn = PrimitiveFCN("densenet121", False, 2).eval()
    copies = {"oneDNN poolings": inference.InferenceCopy(torch.float32, channels_last=False).get(fcn)}
    with mock.patch.object(inference, "_pool_on_onednn", lambda module: None):
        copies["PyTorch poolings"] = inference.InferenceCopy(torch.float32, channels_last=False).get(fcn)
    color, height = torch.randn(1, 3, args.canvas, args.canvas), torch.randn(1, 1, args.canvas, args.canvas)
    with torch.inference_mode():
        outputs = [copy(color, height) for copy in copies.values()]
        print(f"same bits: {torch.equal(*outputs)}")
        times = paired_times({name: partial(copy, color, height) for name, copy in copies.items()}, args.pairs)
    ratios = sorted(slow / fast for fast, slow in zip(times["oneDNN poolings"], times["PyTorch poolings"], strict=True))
    print(", ".join(f"{name} {statistics.median(seconds):.3f} s" for name, seconds in times.items())
          + f"; speed-up {statistics.median(ratios):.3f}x (median of {args.pairs} pairs, {ratios[0]:.3f}-{ratios[-1]:.3f}x)")


if __name__ == "__main__":
    main()
