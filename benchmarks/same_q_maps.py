"""Are this tree's Q maps bit-identical to ``REF``'s? (issue 27: a refactor keeps every number.)

``python benchmarks/same_q_maps.py --against REF``: in two fresh processes, one with this tree's
package and one with ``REF``'s (exported and renamed, as ``pair_inference.py`` does), a seeded
``PushGraspDQN`` (small trunk and DenseNet-121, fp32, 4 rotations, 32 x 32) on one real env
observation gives: its eval-mode Q maps (inference copies), its training-mode maps (autocast path),
the selective maps of the train step (``q_values_at``), and, for the small trunk, the eval and
target maps after 8 learning steps with 2 target updates. Prints each as bit-identical or its
largest difference; exit status 1 if any differs.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from common import RENAMED, export_package

WORKER = r'''
import importlib, sys
import gymnasium as gym
import numpy as np
import torch

package = importlib.import_module(sys.argv[1])
torch.set_num_threads(2)
env = gym.make("PushGrasp-v0", heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=4)
obs, _ = env.reset(seed=7)
out = {}
for backbone in ("small", "densenet121"):
    torch.manual_seed(0)
    model = package.PushGraspDQN("PushGraspPolicy", env, seed=0, learning_starts=0, batch_size=2, target_update_interval=3,
                                 policy_kwargs=dict(num_rotations=4, backbone=backbone, precision="fp32"))
    out[f"{backbone} eval"] = model.policy.q_maps(obs)
    tensors = model.policy.obs_to_tensor(obs)[0]
    with torch.enable_grad():
        out[f"{backbone} train"] = model.q_net.q_maps(tensors).detach().numpy()
        pair = {key: value.repeat(2, *[1] * (value.dim() - 1)) for key, value in tensors.items()}
        selective = model.q_net.q_values_at(pair, torch.tensor([0, 1]), torch.tensor([1, 3]))
        out[f"{backbone} q_values_at"] = selective.detach().numpy()
    if backbone == "small":
        model.learn(8)
        out["small eval after 8 steps"] = model.policy.q_maps(obs)
        with torch.no_grad():
            out["small target after 8 steps"] = model.q_net_target.q_maps(tensors).numpy()
np.savez(sys.argv[2], **out)
'''


def q_maps(package: str, pythonpath: str | None, output: Path) -> dict[str, np.ndarray]:
    env = None if pythonpath is None else {**os.environ, "PYTHONPATH": pythonpath}
    done = subprocess.run([sys.executable, "-c", WORKER, package, str(output)], capture_output=True, text=True, env=env,
                          check=False, timeout=900)
    if done.returncode:
        raise SystemExit(f"{package}: {done.stderr[-2000:]}")
    with np.load(output) as saved:
        return {key: saved[key] for key in saved.files}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", required=True, help="git revision to compare with")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        export_package(args.against, Path(folder))
        reference = q_maps(RENAMED, folder, Path(folder) / "reference.npz")
        ours = q_maps("sb3_pushgrasp", None, Path(folder) / "ours.npz")
    differing = 0
    for key, expected in reference.items():
        same = np.array_equal(expected, ours[key])
        differing += not same
        verdict = "bit-identical" if same else f"differs by {np.abs(expected - ours[key]).max():.3g}"
        print(f"{key:28s} {expected.shape}: {verdict}")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
