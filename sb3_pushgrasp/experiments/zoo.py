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

__all__ = ["ALGO_NAME", "SCRIPTS", "register_with_zoo", "run_zoo", "sample_pushgrasp_params", "sample_reward_bands"]

ALGO_NAME = "pushgrasp_dqn"
SCRIPTS = ("train", "enjoy", "record-video")
ENV_IDS_WITH_BANDS = ("PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspGain-v0")  # piecewise bands


GAMMAS = (0.5, 0.6, 0.7, 0.8, 0.9)  # the paper uses 0.6
BATCH_SIZES = (2, 4, 8)  # the target's full inference costs about 0.1 s per sample at 112^2 on a CPU


def sample_pushgrasp_params(trial: Any, n_actions: int, n_envs: int, additional_args: dict[str, Any]) -> dict[str, Any]:
    """RL-Zoo sampler for the paper's knobs: learning rate, gamma, the epsilon schedule, the
    target update interval and a batch size that fits. The network (``policy_kwargs``) is left
    as configured; the reward bands are sampled by :func:`sample_reward_bands`."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 1e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", GAMMAS),
        "exploration_initial_eps": trial.suggest_float("exploration_initial_eps", 0.3, 1.0),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.0, 0.2),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.1, 0.8),
        "target_update_interval": trial.suggest_int("target_update_interval", 20, 500, log=True),
        "batch_size": trial.suggest_categorical("batch_size", BATCH_SIZES),
    }


def convert_pushgrasp_params(params: dict[str, Any]) -> dict[str, Any]:
    """A stored trial's parameters as algorithm keywords (RL-Zoo's ``--trial-id``): the reward
    bands belong to the env and are left out."""
    reward_keys = ("band_cut_1", "band_cut_2", "push_reward_low", "push_reward_mid", "push_reward_high")
    return {key: value for key, value in params.items() if key not in reward_keys}


def sample_reward_bands(trial: Any) -> dict[str, Any]:
    """``PiecewiseReward`` bands: two cut points in the rate of pixel change tau (the paper's
    0.24 and 0.40) and the three push rewards, increasing (the paper's 0.3, 0.5, 0.7)."""
    first = trial.suggest_float("band_cut_1", 0.15, 0.35)
    second = trial.suggest_float("band_cut_2", first + 0.05, 0.6)
    low = trial.suggest_float("push_reward_low", 0.1, 0.5)
    mid = trial.suggest_float("push_reward_mid", low, 0.7)
    high = trial.suggest_float("push_reward_high", mid, 0.9)
    return {"bands": ((0.10, first, low), (first, second, mid), (second, 1.00, high))}


def _search_objective(objective: Any) -> Any:
    """RL-Zoo's ``ExperimentManager.objective``, with each trial's reward bands in its training
    env and the task reward (successful grasps) in its evaluation env, so that trials with
    different shaping are ranked on the same scale."""
    def search(manager: Any, trial: Any) -> float:
        train_kwargs, eval_kwargs = manager.env_kwargs, manager.eval_env_kwargs
        if manager.env_name.gym_id in ENV_IDS_WITH_BANDS:
            manager.env_kwargs = {**train_kwargs, "reward_kwargs": sample_reward_bands(trial)}
        manager.eval_env_kwargs = {**(eval_kwargs or train_kwargs), "reward": "task"}  # same env, task reward
        try:
            return objective(manager, trial)
        finally:
            manager.env_kwargs, manager.eval_env_kwargs = train_kwargs, eval_kwargs
    search.__wrapped__ = objective  # type: ignore[attr-defined]
    return search


def register_with_zoo(env_id: str | None = None) -> None:
    """Add PushGraspDQN to RL-Zoo's algorithms (``rl_zoo3.utils.ALGOS``) and its sampler to
    ``HYPERPARAMS_SAMPLER``; for one of our env ids, the same sampler serves plain ``dqn`` too
    (RL-Zoo's own sets ``net_arch`` and drops the configured network, which PushGraspPolicy
    rejects), and searches rank trials by the task reward."""
    try:
        from rl_zoo3 import exp_manager, hyperparams_opt, utils
    except ImportError as error:
        raise ValueError(f"zoo needs RL-Zoo and what it imports ({error}): pip install 'sb3-pushgrasp[zoo]'") from None
    from sb3_pushgrasp.dqn import PushGraspDQN
    from sb3_pushgrasp.envs.registration import ENV_IDS
    from sb3_pushgrasp.policies.policy import add_sb3_dqn_alias

    add_sb3_dqn_alias()  # --algo dqn: RL-Zoo builds DQN("PushGraspPolicy", ...) from the config

    utils.ALGOS[ALGO_NAME] = PushGraspDQN
    hyperparams_opt.HYPERPARAMS_SAMPLER[ALGO_NAME] = sample_pushgrasp_params
    hyperparams_opt.HYPERPARAMS_CONVERTER[ALGO_NAME] = convert_pushgrasp_params
    if env_id in ENV_IDS:
        hyperparams_opt.HYPERPARAMS_SAMPLER["dqn"] = sample_pushgrasp_params
        hyperparams_opt.HYPERPARAMS_CONVERTER["dqn"] = convert_pushgrasp_params
        manager = exp_manager.ExperimentManager
        if not hasattr(manager.objective, "__wrapped__"):
            manager.objective = _search_objective(manager.objective)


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
    register_with_zoo(_env_argument(arguments))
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


def _env_argument(arguments: Sequence[str]) -> str | None:
    """The value of ``--env`` in RL-Zoo's arguments, if any."""
    for index, argument in enumerate(arguments):
        if argument == "--env" and index + 1 < len(arguments):
            return arguments[index + 1]
        if argument.startswith("--env="):
            return argument.split("=", 1)[1]
    return None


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
