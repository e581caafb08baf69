"""The parser of ``sb3-pushgrasp``: every command, its description and options."""

from __future__ import annotations

import argparse
import os
from typing import Any

from sb3_pushgrasp.cli import commands as handlers
from sb3_pushgrasp.envs.registration import METHOD_ENV_ID
from sb3_pushgrasp.envs.registration import PAPER_ENV_IDS as PAPER_METHODS
from sb3_pushgrasp.experiments.generalization import ARRANGEMENTS
from sb3_pushgrasp.sim.scene_families import scenario_help

__all__ = ["DESCRIPTIONS", "PAPER_METHODS", "build_parser"]

PROGRAM_DESCRIPTION = "The ``sb3-pushgrasp`` command line (also ``python -m sb3_pushgrasp``)."

DESCRIPTIONS = {
    "train": "Train PushGraspDQN with the config entry of the env id (default "
             "zoo_configs/pushgrasp_dqn_<profile>.yml): progress lines, metrics (actions.csv), checkpoints "
             "(model, replay buffer and random state) at every multiple of --checkpoint-every steps, every "
             "--checkpoint-minutes and on Ctrl-C, then model.zip. Every file is written whole or not at all (a "
             "checkpoint's manifest of sizes and SHA-256 last), so a crash at any moment costs at most the time since "
             "the last checkpoint. --resume goes on from the newest complete checkpoint exactly as if the run had not "
             "stopped.",
    "evaluate": "The greedy policy on fresh seeds (from 1,000,000 on), a line per episode; prints grasp success, "
                "completion, action efficiency, actions, pushes and objects lost per episode and writes them as "
                "JSON. --scenario challenging (or slot) plays every file of its shipped suite --episodes times and "
                "adds a table per file; a scene file's repeats after the first shift each object by a seeded +-3 mm "
                "(along its nearest wall where it has walls).",
    "generalization": "The paper's Table I: groups 1U+5K, 3U+3K, 5U+1K, each novel shape (triangle, semicircle, "
                      "cylinder) appearing --appearances times per group, printed beside the paper's numbers, then "
                      "how each group's scenes were spent: actions, pushes, grasps and objects lost per scene.",
    "ablation": "The paper's Fig. 5: trains and evaluates the four methods (or those named) in "
                "<log-dir>/<env id>; writes ablation.md (beside the paper's 83.5 / 76.1 / 57.3 / 78.5, with each "
                "method's final rolling success and first step at 80 %) and ablation.png. A finished run of the same "
                "env, profile and budget is reused and a checkpointed one resumed, so methods can train in separate "
                "processes and one last call gathers them.",
    "plot": "Rolling grasp success (last --window attempts) versus training step. Runs of one env id (from their "
            "run.json) are drawn as the mean over seeds with a shaded 95 % bootstrap band, one colour per method.",
    "sweep": "Methods x seeds as Ray tasks, each the code path of 'train' into <log-dir>/<env id>/seed_<s>, then "
             "evaluated on each scene family. Finished runs are reused, checkpointed ones resumed; a failed run is "
             "reported while the others go on (exit status 1); Ctrl-C leaves every run resumable. Writes sweep.md "
             "(per method: grasp success, completion and action efficiency as IQM [95 % CI] over seeds and families, "
             "and per family; the first step at 80 % and at 60 % rolling grasp success; the probability of "
             "improvement for the paper's three comparisons and for PushGraspGain-v0 over PushGrasp-v0 and "
             "GraspOnly-v0), sweep.json and sweep.png. An evaluation already written for the same model is reused; "
             "--report-only trains nothing and reports the finished runs. Needs the sweep extra (Ray, rliable).",
    "ship": "Make the best of several finished runs the package's model (what evaluate, visualize, generalization "
            "and record use without --model): the run with the highest final rolling grasp success in training "
            "(last 200 grasp attempts of its actions.csv; ties: earlier first step at 80 %, then lower seed), never "
            "an evaluation. Copies its model.zip and writes its run.json beside it with the candidates' scores.",
    "actions": "What each run did, block by block, from its actions.csv: grasp attempts and their success, the "
               "share of pushes and of rewarded pushes, and how often a grasp that just failed is repeated as it "
               "was (a policy stuck on one spot). --plot draws the push share and grasp success per block.",
    "visualize": "One scene seen from above: colour heightmap, height map, push and grasp Q maps (max over "
                 "rotations), with the chosen action drawn as it is executed.",
    "record": "An MP4 of the greedy policy clearing one scene: the arm seen obliquely every 0.1 s of simulated "
              "time beside the top view the action was chosen from, the action drawn. Needs the video extra "
              "(imageio, imageio-ffmpeg).",
    "scene": "Build a scene and picture what each camera sees (RGB, depth) and the fused top-down maps.",
    "zoo": "RL-Zoo with PushGraspDQN as algo pushgrasp_dqn and the env ids registered: zoo train (the default) "
           "and zoo enjoy are RL-Zoo's scripts; zoo record-video takes RL-Zoo's record_video options and writes "
           "the MP4 of 'record' with the env keywords saved with the run. Works for dqn and pushgrasp_dqn runs.",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-pushgrasp", description=PROGRAM_DESCRIPTION)
    commands = parser.add_subparsers(dest="command", required=True)

    def command(name: str, summary: str, **kwargs: Any) -> argparse.ArgumentParser:
        return commands.add_parser(name, help=summary, description=DESCRIPTIONS[name], **kwargs)

    scene = command("scene", "build a scene and picture what the robot sees")
    scene.add_argument("--scenario", default="random",
                       help=f"{scenario_help()} (default: random)")
    scene.add_argument("--rig", default="dual", choices=["dual", "single", "top"], help="camera rig (default: dual)")
    scene.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    scene.add_argument("--num-objects", type=int, default=10, help="objects for generated scenarios (default: 10)")
    scene.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"],
                       help="paper: 640x480 cameras -> 224x224 heightmap; fast: 320x240 -> 112x112; "
                            "auto: paper on CUDA, fast on CPU, as train (default: auto)")
    scene.add_argument("--out", default="scene.png", help="PNG to write (default: scene.png)")
    scene.set_defaults(handler=handlers.scene_command)

    train = command("train", "train PushGraspDQN (default: the project's method, auto profile)")
    train.add_argument("--env", default=METHOD_ENV_ID,
                       help=f"env id (default: {METHOD_ENV_ID}, the project's method; the paper's: PushGrasp-v0)")
    train.add_argument("--config", help="RL-Zoo style YAML (default: zoo_configs/pushgrasp_dqn_<profile>.yml)")
    train.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"],
                       help="auto: paper on CUDA, fast on CPU (default: auto)")
    train.add_argument("--timesteps", type=int, help="actions to train (default: the config's n_timesteps)")
    train.add_argument("--seed", type=int, default=0, help="seed of the env, exploration and network (default: 0)")
    train.add_argument("--log-dir", help="run folder (default: runs/<env>_<profile>_seed<seed>)")
    train.add_argument("--device", default="auto", help="torch device (default: auto)")
    train.add_argument("--resume", action="store_true",
                       help="continue from the newest complete checkpoint in --log-dir (a damaged or unfinished one is "
                            "skipped, and said so)")
    train.add_argument("--env-process", action="store_true",
                       help="step the env in a worker process, overlapped with the next batch's target values "
                            "(the same run, faster where a core is idle for it)")
    train.add_argument("--checkpoint-every", type=int, default=500,
                       help="a checkpoint at every multiple of this many steps (default: 500)")
    train.add_argument("--checkpoint-minutes", type=float, default=10.0,
                       help="and one after this many minutes since the last, so a hard kill loses minutes (default: 10)")
    train.add_argument("--progress-seconds", type=float, default=30.0,
                       help="seconds between progress lines (steps, rate, ETA, rolling success; default: 30)")
    train.add_argument("--keep-buffers", type=int, default=2,
                       help="checkpointed replay buffers to keep, newest first, so an older checkpoint can take over "
                            "from a damaged newer one; 0 keeps all (default: 2)")
    train.set_defaults(handler=handlers.train_command)

    evaluate = command("evaluate", "greedy policy on fresh seeds: grasp success, completion, ...")
    evaluate.add_argument("--model", help="model .zip (default: the shipped model)")
    evaluate.add_argument("--env", help="env id (default: the model's run.json, else PushGrasp-v0)")
    evaluate.add_argument("--scenario", help="scenario (default: the model's); 'challenging' and 'slot' play every file "
                          "of their shipped suite; a scene file's repeats after the first shift each object by a "
                          "seeded +-3 mm")
    evaluate.add_argument("--episodes", type=int, default=30,
                          help="episodes (per file with 'challenging' or 'slot'; default: 30)")
    evaluate.add_argument("--seed", type=int, default=0, help="episode k plays seed 1,000,000 + seed + k (default: 0)")
    evaluate.add_argument("--output", help="JSON file (default: evaluation.json in the working directory)")
    evaluate.add_argument("--device", default="auto", help="torch device (default: auto)")
    evaluate.add_argument("--no-failure-memory", action="store_true",
                          help="the bare greedy policy: may repeat an action that changed nothing (default: no "
                               "action is tried again, with its neighbours, until the scene changes)")
    evaluate.add_argument("--push-after-failed-grasps", type=int, metavar="K",
                          help="after K grasps in a row that changed nothing, the best untried push (not the "
                               "protocol: recorded in the JSON, never reused by the sweep; default: off)")
    evaluate.add_argument("--memory-pushes", choices=("best", "shear"),
                          help="which push that rule takes: the best untried one anywhere, or among the "
                               "boundary-shear pushes (recorded in the JSON; default: the model's, else best)")
    evaluate.add_argument("--memory-grasps", choices=("any", "pads"),
                          help="which grasps the memory chooses among: every untried one, or those where both "
                               "open pads land on free space while any is untried (recorded in the JSON; "
                               "default: the model's, else any)")
    evaluate.set_defaults(handler=handlers.evaluate_command)

    general = command("generalization", "the paper's Table I: novel shapes in 1U+5K, 3U+3K, 5U+1K")
    general.add_argument("--model", help="model .zip (default: the shipped model)")
    general.add_argument("--appearances", type=int, default=30,
                         help="appearances of each novel shape per group (default: 30, the paper's)")
    general.add_argument("--seed", type=int, default=0, help="seed of the scenes (default: 0)")
    general.add_argument("--arrangement", default="scattered", choices=ARRANGEMENTS,
                         help="how the six objects lie: apart (the default), in one cluster 2 mm apart, or in "
                              "groups 0.5 mm apart (the challenging arrangements)")
    general.add_argument("--output", help="also write the counts, the arrangement, under 'aims' the grasps aimed "
                         "at each novel shape (held, and held at the first grasp aimed at the object), and under "
                         "'activity' each group's actions, pushes, grasps and objects lost, to this JSON file")
    general.set_defaults(handler=handlers.generalization_command)

    ablation = command("ablation", "the paper's Fig. 5: four methods, one budget")
    ablation.add_argument("--timesteps", type=int, help="actions per method (default: the config's)")
    ablation.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"],
                          help="auto: paper on CUDA, fast on CPU (default: auto)")
    ablation.add_argument("--seed", type=int, default=0, help="training and evaluation seed (default: 0)")
    ablation.add_argument("--episodes", type=int, default=30, help="evaluation episodes per method (default: 30)")
    ablation.add_argument("--config", help="RL-Zoo style YAML (default: zoo_configs/pushgrasp_dqn_<profile>.yml)")
    ablation.add_argument("--log-dir", default=os.path.join("runs", "ablation"),
                          help="folder of the runs, one per env id (default: runs/ablation)")
    ablation.add_argument("--methods", nargs="+", metavar="ENV_ID",
                          help="env ids to run (default: all four); finished runs in --log-dir are reused")
    ablation.set_defaults(handler=handlers.ablation_command)

    sweep = command("sweep", "methods x seeds on Ray, evaluated per scene family, IQM [95%% CI] over seeds")
    sweep.add_argument("--methods", nargs="+", metavar="ENV_ID", default=list(PAPER_METHODS),
                       help="env ids (default: the four methods of Fig. 5)")
    sweep.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="seeds of each method (default: 0 1 2)")
    sweep.add_argument("--timesteps", type=int, help="actions per run (default: the config's)")
    sweep.add_argument("--profile", default="auto", choices=["paper", "fast", "auto"],
                       help="auto: paper on CUDA, fast on CPU (default: auto)")
    sweep.add_argument("--config", help="RL-Zoo style YAML (default: zoo_configs/pushgrasp_dqn_<profile>.yml)")
    sweep.add_argument("--log-dir", default=os.path.join("runs", "sweep"),
                       help="runs go to <log-dir>/<env id>/seed_<s> (default: runs/sweep)")
    sweep.add_argument("--episodes", type=int, default=50, help="evaluation episodes per run and family (default: 50)")
    sweep.add_argument("--scenarios", nargs="+", default=["random"],
                       help="scene families to evaluate on, e.g. random covering gathering challenging (default: random)")
    sweep.add_argument("--cpus-per-run", type=int, default=1, help="cores (and torch threads) per run (default: 1)")
    sweep.add_argument("--num-cpus", type=int, help="cores of the local Ray (default: all of this machine's)")
    sweep.add_argument("--address", help="join a Ray cluster: auto or ray://host:port (default: start a local Ray)")
    sweep.add_argument("--progress-seconds", type=float, default=30.0,
                       help="seconds between progress lines per run (default: 30)")
    sweep.add_argument("--report-only", action="store_true",
                       help="no training: the tables of the runs already trained and evaluated, the others listed")
    sweep.set_defaults(handler=handlers.sweep_command)

    ship = command("ship", "make the best finished run (by training-time grasp success) the package's model")
    ship.add_argument("run_dirs", nargs="+", help="finished run folders (model.zip, run.json, actions.csv)")
    ship.add_argument("--env-id", default=METHOD_ENV_ID,
                      help=f"every run must have trained this env (default: {METHOD_ENV_ID}, the project's method)")
    ship.add_argument("--output", help="model .zip to write, run.json beside it (default: the package's shipped model)")
    ship.set_defaults(handler=handlers.ship_command)

    plot = command("plot", "training curves from run folders -> PNG")
    plot.add_argument("log_dirs", nargs="+", help="run folders holding actions.csv")
    plot.add_argument("--output", default="training.png", help="PNG to write (default: training.png)")
    plot.add_argument("--window", type=int, default=200, help="grasp attempts in the rolling rate (default: 200)")
    plot.set_defaults(handler=handlers.plot_command)

    actions = command("actions", "what runs did, per block of actions -> Markdown table")
    actions.add_argument("log_dirs", nargs="+", help="run folders holding actions.csv")
    actions.add_argument("--block", type=int, default=250, help="actions per row (default: 250)")
    actions.add_argument("--plot", metavar="PNG", help="also draw push share and grasp success per block, one line per run")
    actions.add_argument("--summary", type=int, metavar="LAST",
                         help="instead, one row per run over its LAST actions, with the first step at which the rolling "
                              "grasp success over 200 attempts reached 70 %% and the minute of the run it came at")
    actions.set_defaults(handler=handlers.actions_command)

    visualize = command("visualize", "one scene with its push and grasp Q maps -> PNG")
    visualize.add_argument("--model", help="model .zip (default: the shipped model)")
    visualize.add_argument("--scenario", help="scenario (default: the model's)")
    visualize.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    visualize.add_argument("--output", default="qmaps.png", help="PNG to write (default: qmaps.png)")
    visualize.set_defaults(handler=handlers.visualize_command)

    record = command("record", "MP4 of the greedy policy clearing a scene, each action drawn")
    record.add_argument("--model", help="model .zip (default: the shipped model)")
    record.add_argument("--env", help="env id (default: the model's run.json, else PushGrasp-v0)")
    record.add_argument("--scenario", help="scenario (default: the model's)")
    record.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    record.add_argument("--max-actions", type=int, default=60, help="stop after this many actions (default: 60)")
    record.add_argument("--fps", type=float, default=10.0,
                        help="video frames per second; a frame is 0.1 s of simulated time (default: 10, real time)")
    record.add_argument("--output", default="episode.mp4", help="MP4 to write (default: episode.mp4)")
    record.add_argument("--strip", help="also write a PNG of four frames of the episode")
    record.add_argument("--device", default="auto", help="torch device (default: auto)")
    record.set_defaults(handler=handlers.record_command)

    zoo = command("zoo", "RL-Zoo with PushGraspDQN as algo 'pushgrasp_dqn': zoo [train|enjoy|record-video] ARGS",
                  add_help=False)
    zoo.add_argument("zoo_args", nargs=argparse.REMAINDER, metavar="[train|enjoy|record-video] ARGS",
                     help="the script (default: train), then its RL-Zoo arguments")
    zoo.set_defaults(handler=handlers.zoo_command)
    return parser
