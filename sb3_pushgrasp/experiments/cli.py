"""The ``sb3-pushgrasp`` command line (also ``python -m sb3_pushgrasp``)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

import numpy as np

__all__ = ["main"]


class UsageError(Exception):
    """A bad argument: printed as one line, exit status 2."""


def _scene(args: argparse.Namespace) -> int:
    import cv2

    from sb3_pushgrasp.experiments.pictures import scene_picture
    from sb3_pushgrasp.profiles import get_profile
    from sb3_pushgrasp.sim.scenes import generate_scene
    from sb3_pushgrasp.sim.tabletop import Tabletop

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise UsageError(f"cannot write {args.out!r}: folder {folder!r} does not exist or is not writable")
    profile = get_profile(args.profile)
    rng = np.random.default_rng(args.seed)
    spec = generate_scene(args.scenario, rng, num_objects=args.num_objects)
    with Tabletop(args.rig, profile.heightmap_size, profile.camera_image_size) as table:
        kept = table.load_scene(spec)
        heightmap, images = table.observe()
        picture = scene_picture(images, heightmap)
    if not cv2.imwrite(args.out, picture[..., ::-1]):
        raise UsageError(f"cannot write {args.out!r}: OpenCV could not encode a PNG there")
    seen = float(heightmap.seen.mean())
    print(f"{args.scenario} scene, seed {args.seed}: {len(kept)} of {len(spec.objects)} objects in the workspace; "
          f"{args.rig} rig ({len(images)} camera(s), {profile.camera_image_size[0]}x{profile.camera_image_size[1]}) "
          f"-> {profile.heightmap_size}x{profile.heightmap_size} heightmap, {seen:.1%} of pixels seen; wrote {args.out}")
    return 0


def _train(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.train import train

    result = train(args.env, args.config, args.profile, args.timesteps, args.seed, args.log_dir, args.device, args.resume,
                   args.checkpoint_every, args.keep_buffers, progress_seconds=args.progress_seconds,
                   checkpoint_minutes=args.checkpoint_minutes)
    if result.interrupted:
        return 130
    print(f"trained {result.timesteps} steps; model: {result.model_path}; logs: {result.log_dir}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.evaluate import evaluate, format_suite_table, format_table

    result = evaluate(_model_path(args.model), args.env, args.scenario, args.episodes, args.seed, args.output,
                      device=args.device, progress=True)
    if "per_file" in result:
        print(format_suite_table(result["per_file"], result))
    print(format_table(result))
    print(f"wrote {result['output']}")
    return 0


def _generalization(args: argparse.Namespace) -> int:
    import json

    from sb3_pushgrasp.experiments.generalization import format_generalization, generalization

    table = generalization(_model_path(args.model), args.appearances, args.seed, progress=True)
    text = format_generalization(table)
    print(text)
    if args.output:
        with open(args.output, "w", encoding="utf-8") as handle:
            json.dump(table, handle, indent=2)
    return 0


def _ablation(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.ablation import ablation, format_ablation

    try:
        results = ablation(args.log_dir, args.timesteps, args.profile, args.seed, args.episodes, args.config,
                           methods=args.methods)
    except KeyboardInterrupt:
        print("interrupted: the checkpoint is saved; the same command resumes it", file=sys.stderr)
        return 130
    print(format_ablation(results))
    print(f"wrote {os.path.join(args.log_dir, 'ablation.md')} and ablation.png")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.plot import plot_runs

    print(f"wrote {plot_runs(args.log_dirs, args.output, args.window)}")
    return 0


def _visualize(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.visualize import visualize

    result = visualize(_model_path(args.model), args.output, args.scenario, args.seed)
    print(f"chose {result['primitive']} at pixel {result['pixel']}, rotation {result['rotation']} "
          f"(Q {result['q_value']:.3f}); wrote {result['output']}")
    return 0


def _record(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.record import record_model

    result = record_model(_model_path(args.model), args.output, args.env, args.scenario, args.seed, args.max_actions,
                          args.fps, args.strip, args.device)
    also = f" and {args.strip}" if args.strip else ""
    print(f"{result['summary']} in {result['actions']} actions; wrote {result['output']}{also}")
    return 0


def _zoo(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.zoo import run_zoo

    return run_zoo(args.zoo_args[1:] if args.zoo_args[:1] == ["--"] else args.zoo_args)


def _model_path(model: str | None) -> str:
    if model is not None:
        return model
    from sb3_pushgrasp.experiments.shipped import shipped_model

    return shipped_model()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-pushgrasp", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    scene = commands.add_parser("scene", help="build a scene and picture what the robot sees")
    scene.add_argument("--scenario", default="random",
                       help="random, gathering, covering, packed, challenging, a mix like 3U+3K, or a scene file "
                            "(default: random)")
    scene.add_argument("--rig", default="dual", choices=["dual", "single", "top"], help="camera rig (default: dual)")
    scene.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    scene.add_argument("--num-objects", type=int, default=10, help="objects for generated scenarios (default: 10)")
    scene.add_argument("--profile", default="paper", choices=["paper", "fast"],
                       help="paper: 640x480 cameras -> 224x224 heightmap; fast: 320x240 -> 112x112 (default: paper)")
    scene.add_argument("--out", default="scene.png", help="PNG to write (default: scene.png)")
    scene.set_defaults(handler=_scene)

    train = commands.add_parser("train", help="train PushGraspDQN (default: the paper's method, auto profile)")
    train.add_argument("--env", default="PushGrasp-v0", help="env id (default: PushGrasp-v0)")
    train.add_argument("--config", help="RL-Zoo style YAML (default: zoo_configs/pushgrasp_dqn_<profile>.yml)")
    train.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"],
                       help="auto: paper on CUDA, fast on CPU (default: auto)")
    train.add_argument("--timesteps", type=int, help="actions to train (default: the config's n_timesteps)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--log-dir", help="run folder (default: runs/<env>_<profile>_seed<seed>)")
    train.add_argument("--device", default="auto", help="torch device (default: auto)")
    train.add_argument("--resume", action="store_true", help="continue from the newest checkpoint in --log-dir")
    train.add_argument("--checkpoint-every", type=int, default=500,
                       help="a checkpoint at every multiple of this many steps (default: 500)")
    train.add_argument("--checkpoint-minutes", type=float, default=10.0,
                       help="and one after this many minutes since the last, so a hard kill loses minutes (default: 10)")
    train.add_argument("--progress-seconds", type=float, default=30.0,
                       help="seconds between progress lines (steps, rate, ETA, rolling success; default: 30)")
    train.add_argument("--keep-buffers", type=int, default=1,
                       help="checkpointed replay buffers to keep, newest first; 0 keeps all (default: 1)")
    train.set_defaults(handler=_train)

    evaluate = commands.add_parser("evaluate", help="greedy policy on fresh seeds: grasp success, completion, ...")
    evaluate.add_argument("--model", help="model .zip (default: the shipped model)")
    evaluate.add_argument("--env", help="env id (default: the model's run.json, else PushGrasp-v0)")
    evaluate.add_argument("--scenario", help="scenario (default: the model's); 'challenging' plays every file of the "
                          "shipped suite; a scene file's repeats after the first shift each object by a seeded +-3 mm")
    evaluate.add_argument("--episodes", type=int, default=30, help="episodes (per file with 'challenging'; default: 30)")
    evaluate.add_argument("--seed", type=int, default=0)
    evaluate.add_argument("--output", help="JSON file (default: evaluation.json in the working directory)")
    evaluate.add_argument("--device", default="auto")
    evaluate.set_defaults(handler=_evaluate)

    general = commands.add_parser("generalization", help="the paper's Table I: novel shapes in 1U+5K, 3U+3K, 5U+1K")
    general.add_argument("--model", help="model .zip (default: the shipped model)")
    general.add_argument("--appearances", type=int, default=30, help="appearances of each novel shape per group")
    general.add_argument("--seed", type=int, default=0)
    general.add_argument("--output", help="JSON file for the counts")
    general.set_defaults(handler=_generalization)

    ablation = commands.add_parser("ablation", help="the paper's Fig. 5: four methods, one budget")
    ablation.add_argument("--timesteps", type=int, help="actions per method (default: the config's)")
    ablation.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"])
    ablation.add_argument("--seed", type=int, default=0)
    ablation.add_argument("--episodes", type=int, default=30, help="evaluation episodes per method")
    ablation.add_argument("--config", help="RL-Zoo style YAML (default: zoo_configs/pushgrasp_dqn_<profile>.yml)")
    ablation.add_argument("--log-dir", default=os.path.join("runs", "ablation"))
    ablation.add_argument("--methods", nargs="+", metavar="ENV_ID",
                          help="env ids to run (default: all four); finished runs in --log-dir are reused")
    ablation.set_defaults(handler=_ablation)

    plot = commands.add_parser("plot", help="training curves from run folders -> PNG")
    plot.add_argument("log_dirs", nargs="+", help="run folders holding actions.csv")
    plot.add_argument("--output", default="training.png")
    plot.add_argument("--window", type=int, default=200, help="grasp attempts in the rolling rate (default: 200)")
    plot.set_defaults(handler=_plot)

    visualize = commands.add_parser("visualize", help="one scene with its push and grasp Q maps -> PNG")
    visualize.add_argument("--model", help="model .zip (default: the shipped model)")
    visualize.add_argument("--scenario", help="scenario (default: the model's)")
    visualize.add_argument("--seed", type=int, default=0)
    visualize.add_argument("--output", default="qmaps.png")
    visualize.set_defaults(handler=_visualize)

    record = commands.add_parser("record", help="MP4 of the greedy policy clearing a scene, each action drawn")
    record.add_argument("--model", help="model .zip (default: the shipped model)")
    record.add_argument("--env", help="env id (default: the model's run.json, else PushGrasp-v0)")
    record.add_argument("--scenario", help="scenario (default: the model's)")
    record.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    record.add_argument("--max-actions", type=int, default=60, help="stop after this many actions (default: 60)")
    record.add_argument("--fps", type=float, default=10.0,
                        help="video frames per second; a frame is 0.1 s of simulated time (default: 10, real time)")
    record.add_argument("--output", default="episode.mp4", help="MP4 to write (default: episode.mp4)")
    record.add_argument("--strip", help="also write a PNG of four frames of the episode")
    record.add_argument("--device", default="auto")
    record.set_defaults(handler=_record)

    zoo = commands.add_parser("zoo", add_help=False,
                              help="RL-Zoo with PushGraspDQN as algo 'pushgrasp_dqn': zoo [train|enjoy|record-video] ARGS")
    zoo.add_argument("zoo_args", nargs=argparse.REMAINDER,
                     help="train (default), enjoy or record-video, then the arguments of RL-Zoo's script")
    zoo.set_defaults(handler=_zoo)
    return parser


def _is_usage_error(error: Exception) -> bool:
    """Bad input the user can fix: a bad argument, a bad value, weights that cannot be had."""
    if isinstance(error, (UsageError, ValueError)):
        return True
    backbones = sys.modules.get("sb3_pushgrasp.policies.backbones")  # not loaded: the error is not one of its
    return backbones is not None and isinstance(error, backbones.WeightsUnavailableError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; bad input prints one line and returns 2. Torch and PyBullet load inside
    the commands, so ``--help`` and usage errors answer at once."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["zoo"] and argv[1:2] not in (["-h"], ["--help"]):
        argv = ["zoo", "--", *argv[1:]]  # every later argument belongs to RL-Zoo
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except Exception as error:
        if not _is_usage_error(error):
            raise
        print(f"sb3-pushgrasp {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
