"""What each ``sb3-pushgrasp`` command does with its parsed arguments: a thin call into the library
(:mod:`sb3_pushgrasp.experiments`), the result printed. Torch and PyBullet load inside each."""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

__all__ = ["UsageError"]


class UsageError(Exception):
    """A bad argument: printed as one line, exit status 2."""


def scene_command(args: argparse.Namespace) -> int:
    import cv2

    from sb3_pushgrasp.experiments.pictures import scene_picture
    from sb3_pushgrasp.profiles import get_profile
    from sb3_pushgrasp.sim.scenes import generate_scene
    from sb3_pushgrasp.sim.tabletop import Tabletop

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise UsageError(f"cannot write {args.out!r}: folder {folder!r} does not exist or is not writable")
    from sb3_pushgrasp.experiments.train import resolve_profile

    profile = get_profile(resolve_profile(args.profile))
    rng = np.random.default_rng(args.seed)
    spec = generate_scene(args.scenario, rng, num_objects=args.num_objects)
    with Tabletop(args.rig, profile.heightmap_size, profile.camera_image_size) as table:
        kept = table.load_scene(spec)
        heightmap, images = table.observe(whole_table=True)
        picture = scene_picture(images, heightmap, table.bounds)
    if not cv2.imwrite(args.out, picture[..., ::-1]):
        raise UsageError(f"cannot write {args.out!r}: OpenCV could not encode a PNG there")
    seen = float(heightmap.seen.mean())
    print(f"{args.scenario} scene, seed {args.seed}: {len(kept)} of {len(spec.objects)} objects in the workspace; "
          f"{args.rig} rig ({len(images)} camera(s), {profile.camera_image_size[0]}x{profile.camera_image_size[1]}) "
          f"-> {profile.heightmap_size}x{profile.heightmap_size} heightmap, {seen:.1%} of pixels seen; wrote {args.out}")
    return 0


def train_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.train import train

    result = train(args.env, args.config, args.profile, args.timesteps, args.seed, args.log_dir, args.device, args.resume,
                   args.checkpoint_every, args.keep_buffers, progress_seconds=args.progress_seconds,
                   checkpoint_minutes=args.checkpoint_minutes, env_process=args.env_process)
    if result.interrupted:
        return 130
    print(f"trained {result.timesteps} steps; model: {result.model_path}; logs: {result.log_dir}")
    return 0


def evaluate_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.evaluate import evaluate, format_suite_table, format_table

    result = evaluate(_model_path(args.model), args.env, args.scenario, args.episodes, args.seed, args.output,
                      device=args.device, progress=True, memory=not args.no_failure_memory,
                      push_after=args.push_after_failed_grasps, pushes=args.memory_pushes,
                      grasps=args.memory_grasps)
    if "per_file" in result:
        print(format_suite_table(result["per_file"], result))
    print(format_table(result))
    print(f"wrote {result['output']}")
    return 0


def generalization_command(args: argparse.Namespace) -> int:
    import json

    from sb3_pushgrasp.experiments.generalization import (format_activity, format_aims, format_generalization,
                                                          generalization)

    activity: dict[str, dict[str, int]] = {}
    aims: dict[str, dict[str, dict[str, int]]] = {}
    table = generalization(_model_path(args.model), args.appearances, args.seed, progress=True, activity=activity,
                           arrangement=args.arrangement, aims=aims)
    print(format_generalization(table))
    print()
    print(format_aims(aims, table))
    print()
    print(format_activity(activity))
    if args.output:
        with open(args.output, "w", encoding="utf-8") as handle:
            json.dump({**table, "arrangement": args.arrangement, "activity": activity, "aims": aims}, handle, indent=2)
    return 0


def ablation_command(args: argparse.Namespace) -> int:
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


def sweep_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.sweep import format_sweep, report, sweep

    if args.report_only:
        summary = report(args.methods, args.seeds, args.log_dir, args.episodes, args.scenarios)
    else:
        try:
            summary = sweep(args.methods, args.seeds, args.log_dir, args.timesteps, args.profile, args.config,
                            args.episodes, args.scenarios, args.cpus_per_run, args.num_cpus, args.address,
                            args.progress_seconds)
        except KeyboardInterrupt:
            return 130
    print(format_sweep(summary))
    print(f"wrote {os.path.join(args.log_dir, 'sweep.md')}, sweep.json and sweep.png")
    return 1 if summary["failed"] else 0


def ship_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.ship import format_candidates, ship

    run = ship(args.run_dirs, args.output, args.env_id)
    print(format_candidates(run))
    print(f"shipped {run['selected_by']['source']} (seed {run['seed']}) as {args.output or 'the package model'}")
    return 0


def plot_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.plot import plot_runs

    print(f"wrote {plot_runs(args.log_dirs, args.output, args.window)}")
    return 0


def actions_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.actions_table import format_action_blocks, format_run_summaries, plot_action_blocks

    if args.summary is not None:
        print(format_run_summaries(args.log_dirs, args.summary))
        return 0
    print("\n\n".join(format_action_blocks(log_dir, args.block) for log_dir in args.log_dirs))
    if args.plot:
        print(f"wrote {plot_action_blocks(args.log_dirs, args.plot, args.block)}")
    return 0


def visualize_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.visualize import visualize

    result = visualize(_model_path(args.model), args.output, args.scenario, args.seed)
    print(f"chose {result['primitive']} at pixel {result['pixel']}, rotation {result['rotation']} "
          f"(Q {result['q_value']:.3f}); wrote {result['output']}")
    return 0


def record_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.record import record_model

    result = record_model(_model_path(args.model), args.output, args.env, args.scenario, args.seed, args.max_actions,
                          args.fps, args.strip, args.device)
    also = f" and {args.strip}" if args.strip else ""
    print(f"{result['summary']} in {result['actions']} actions; wrote {result['output']}{also}")
    return 0


def zoo_command(args: argparse.Namespace) -> int:
    from sb3_pushgrasp.experiments.zoo import run_zoo

    return run_zoo(args.zoo_args[1:] if args.zoo_args[:1] == ["--"] else args.zoo_args)


def _model_path(model: str | None) -> str:
    if model is not None:
        return model
    from sb3_pushgrasp.experiments.shipped import shipped_model

    return shipped_model()
