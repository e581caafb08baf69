"""``sb3-pushgrasp zoo [train|enjoy|record-video] ...``: RL-Zoo's scripts with PushGraspDQN
registered as algo ``pushgrasp_dqn`` and the env ids registered, for ``dqn`` and ``pushgrasp_dqn``.

``train`` and ``enjoy`` are RL-Zoo's own. ``record-video`` takes RL-Zoo's ``record_video``
arguments but applies the env keywords saved with the run (the config's ``env_kwargs`` and
``args.yml``; RL-Zoo's script reads only the latter) and writes this project's MP4
(:mod:`sb3_pushgrasp.experiments.record`).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any

__all__ = ["ALGO_NAME", "SCRIPTS", "register_with_zoo", "run_zoo"]

ALGO_NAME = "pushgrasp_dqn"
SCRIPTS = ("train", "enjoy", "record-video")


def register_with_zoo() -> None:
    """Add PushGraspDQN to RL-Zoo's algorithms (``rl_zoo3.utils.ALGOS``)."""
    try:
        from rl_zoo3 import utils
    except ImportError as error:
        raise ValueError(f"zoo needs RL-Zoo and what it imports ({error}): pip install 'sb3-pushgrasp[zoo]'") from None
    import sb3_pushgrasp  # noqa: F401  (env ids and the policy alias)
    from sb3_pushgrasp.dqn import PushGraspDQN

    utils.ALGOS[ALGO_NAME] = PushGraspDQN


def _run_script(script: Any, name: str, arguments: Sequence[str]) -> int:
    saved = sys.argv
    sys.argv = [f"rl_zoo3.{name}", *arguments]
    try:
        script()
    finally:
        sys.argv = saved
    return 0


def run_zoo(arguments: Sequence[str]) -> int:
    """Run RL-Zoo's ``train`` (default), ``enjoy`` or our ``record-video`` with ``arguments``."""
    arguments = list(arguments)
    script = arguments.pop(0) if arguments[:1] and arguments[0] in SCRIPTS else "train"
    register_with_zoo()
    if script == "train":
        from rl_zoo3.train import train

        return _run_script(train, "train", arguments)
    if script == "enjoy":
        try:
            from rl_zoo3.enjoy import enjoy
        except ImportError as error:
            raise ValueError(f"RL-Zoo's enjoy cannot be imported ({error}): pip install 'sb3-pushgrasp[zoo]'") from None
        return _run_script(enjoy, "enjoy", arguments)
    return record_video(arguments)


def _video_parser() -> argparse.ArgumentParser:
    from rl_zoo3.utils import StoreDict

    parser = argparse.ArgumentParser(prog="sb3-pushgrasp zoo record-video",
                                     description="MP4 of a run trained with 'sb3-pushgrasp zoo train' (RL-Zoo's options)")
    parser.add_argument("--env", default="PushGrasp-v0", help="env id (default: PushGrasp-v0)")
    parser.add_argument("-f", "--folder", default="logs", help="RL-Zoo log folder (default: logs)")
    parser.add_argument("-o", "--output-folder", help="folder for the video (default: the run's videos/)")
    parser.add_argument("--algo", default=ALGO_NAME, help=f"dqn or {ALGO_NAME} (default: {ALGO_NAME})")
    parser.add_argument("-n", "--n-timesteps", type=int, default=60, help="actions at most (default: 60)")
    parser.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    parser.add_argument("--exp-id", type=int, default=0, help="experiment id (default: 0, the latest)")
    parser.add_argument("--load-best", action="store_true", help="the best model instead of the last")
    parser.add_argument("--load-checkpoint", type=int, help="the checkpoint of this many steps")
    parser.add_argument("--load-last-checkpoint", action="store_true", help="the newest checkpoint")
    parser.add_argument("--env-kwargs", type=str, nargs="+", action=StoreDict, help="env keywords over the saved ones")
    parser.add_argument("--fps", type=float, default=10.0, help="video frames per second (default: 10, real time)")
    return parser


def saved_env_kwargs(run_folder: str, env_id: str) -> dict[str, Any]:
    """The env keywords a zoo run was trained with: its config's ``env_kwargs``, then ``args.yml``'s."""
    import yaml
    from rl_zoo3.utils import get_saved_hyperparams

    hyperparams, _ = get_saved_hyperparams(os.path.join(run_folder, env_id))
    kwargs = dict(hyperparams.get("env_kwargs") or {})
    args_path = os.path.join(run_folder, env_id, "args.yml")
    if os.path.isfile(args_path):
        with open(args_path, encoding="utf-8") as handle:
            kwargs.update(yaml.load(handle, Loader=yaml.UnsafeLoader).get("env_kwargs") or {})
    return kwargs


def record_video(arguments: Sequence[str]) -> int:
    """``zoo record-video``: find the run like RL-Zoo, make its env with the saved keywords, record."""
    from rl_zoo3.utils import ALGOS, get_model_path

    from sb3_pushgrasp.experiments.record import record
    from sb3_pushgrasp.experiments.train import make_env

    args = _video_parser().parse_args(list(arguments))
    if args.algo not in ALGOS:
        raise ValueError(f"unknown algo {args.algo!r}; allowed: dqn, {ALGO_NAME}")
    try:
        name, model_path, run_folder = get_model_path(args.exp_id, args.folder, args.algo, args.env, args.load_best,
                                                      args.load_checkpoint, args.load_last_checkpoint)
    except (AssertionError, ValueError) as error:
        raise ValueError(f"no {args.algo} model for {args.env} in {args.folder!r}: {error}") from None
    kwargs = {**saved_env_kwargs(run_folder, args.env), **(args.env_kwargs or {}), "render_mode": "rgb_array"}
    env = make_env(args.env, kwargs)
    try:
        model = ALGOS[args.algo].load(model_path, device="cpu", buffer_size=1)
        folder = args.output_folder or os.path.join(run_folder, "videos")
        os.makedirs(folder, exist_ok=True)
        output = os.path.join(folder, f"{name}-seed{args.seed}.mp4")
        result = record(model, env, output, args.seed, args.n_timesteps, args.fps)
    finally:
        env.close()
    print(f"{result['summary']} in {result['actions']} actions; wrote {output}")
    return 0
