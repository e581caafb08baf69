#!/bin/bash
# Issues 28 and 29 on the Franka Hand with the finger speed cap (2026-12-18): the project's method
# (PushGraspGain-v0) and the paper's four methods trained the same way (the fast profile of
# zoo_configs/pushgrasp_dqn_fast.yml pinned to fp32: fast_fp32.yml beside this script; 3000 actions,
# random 10-object scenes), each evaluated on random, covering and gathering scenes (50 episodes
# each), the challenging suite (60) and the lone cube. Runs go to runs/franka_hand/<env id>/seed_<s>;
# their small files are copied next to this script after every stage (collect.py), with the report
# (sweep.md). Restartable: finished runs and evaluations are reused, checkpointed runs resumed.
# From the repository root:
#   PILOT_DESIGN=C nohup nice -n 5 docs/results/franka_hand/grid.sh [STAGE ...] > runs/franka_hand.log 2>&1 &
# Stages (default: all, in this order):
#   method  PushGraspGain-v0 seeds 0-2; seeds 0 and 1 are the pilot's runs of PILOT_DESIGN
#           (docs/results/pilot_gain/pilot.sh), linked, not retrained (its config must be
#           fast_fp32.yml's entry)
#   paper   the paper's four methods, seeds 0-2 (GraspOnly-v0 first)
#   more    seeds 3 and 4 of PushGrasp-v0 and GraspOnly-v0
#   report  the tables of everything finished (sweep.md)
cd "$(dirname "$0")/../../.."
HERE=docs/results/franka_hand
RUNS=runs/franka_hand
# grasp only first: issue 28 holds the method against it on the challenging suite
PAPER="GraspOnly-v0 PushGrasp-v0 PushGraspSingleView-v0 PushGraspSingleReward-v0"
COMMON="--profile fast --config $HERE/fast_fp32.yml --episodes 50 --scenarios random covering gathering challenging --num-cpus 2 --cpus-per-run 1 --log-dir $RUNS --progress-seconds 300"

link_pilot() {  # the pilot's finished runs of PILOT_DESIGN as the method's seeds 0 and 1
    local seed source
    for seed in 0 1; do
        source="runs/pilot_gain/${PILOT_DESIGN:?set PILOT_DESIGN to the pilot design chosen (A or C)}/seed_$seed"
        [ -e "$RUNS/PushGraspGain-v0/seed_$seed" ] && continue
        [ -f "$source/model.zip" ] || { echo "$source is not finished: the method stage trains seed $seed itself"; continue; }
        mkdir -p "$RUNS/PushGraspGain-v0" && ln -s "$(realpath "$source")" "$RUNS/PushGraspGain-v0/seed_$seed"
    done
}
finish_stage() {  # lone cube, copies, report
    docs/results/new_physics/lone_cube.sh "$RUNS"
    .venv/bin/python docs/results/new_physics/collect.py "$RUNS" "$HERE" > /dev/null
    .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGraspGain-v0 $PAPER --seeds 0 1 2 3 4 --report-only > /dev/null \
        && cp "$RUNS/sweep.md" "$HERE/sweep.md"
}
stage() {
    case "$1" in
        # seed 2 first: runs start in the order given, so its training shares the machine with the
        # evaluation of the linked seeds instead of waiting for both
        method) link_pilot; .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGraspGain-v0 --seeds 2 0 1 ;;
        paper) .venv/bin/sb3-pushgrasp sweep $COMMON --methods $PAPER --seeds 0 1 2 ;;
        more) .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGrasp-v0 GraspOnly-v0 --seeds 3 4 ;;
        report) ;;
        *) echo "unknown stage $1 (allowed: method paper more report)" >&2; return 1 ;;
    esac && finish_stage
}
while pgrep -f "sb3-pushgrasp (sweep|train)|pilot_gain/pilot.sh" > /dev/null; do sleep 60; done  # the machine to itself
stages=("$@")
[ ${#stages[@]} -eq 0 ] && stages=(method paper more report)
for name in "${stages[@]}"; do stage "$name" || exit 1; done
