#!/bin/bash
# Issue 46, item 2: the project's method (PushGraspGain-v0) and grasp only trained on the blend with
# slots (slot_blend.yml beside this script), seeds 0-2, each evaluated on the slot family, random,
# covering, gathering and the challenging suite (24 episodes a family). Runs go to
# runs/slot_blend/<env id>/seed_<s>; after each stage their small files are copied here
# (sb3-pushgrasp sweep --report-only writes sweep.md). Restartable: finished runs and evaluations are
# reused, checkpointed runs resumed. From the repository root:
#   nohup nice -n 5 docs/results/slot_blend/grid.sh [SEED ...] > runs/slot_blend.log 2>&1 &
cd "$(dirname "$0")/../../.."
HERE=docs/results/slot_blend
RUNS=runs/slot_blend
COMMON="--profile fast --config $HERE/slot_blend.yml --episodes 24 --scenarios slot random covering gathering challenging --num-cpus 2 --cpus-per-run 1 --log-dir $RUNS --progress-seconds 300"
METHODS="PushGraspGain-v0 GraspOnly-v0"
collect() {  # the small files of every finished or running run, next to this script
    for run in "$RUNS"/*/seed_*; do
        [ -d "$run" ] || continue
        dest="$HERE/${run#"$RUNS"/}"
        mkdir -p "$dest"
        cp -f "$run"/*.csv "$run"/*.json "$dest"/ 2>/dev/null
        cp -rf "$run"/eval* "$dest"/ 2>/dev/null
    done
}
for seed in "${@:-0 1 2}"; do
    for s in $seed; do
        .venv/bin/sb3-pushgrasp sweep $COMMON --methods $METHODS --seeds "$s"
        collect
    done
done
.venv/bin/sb3-pushgrasp sweep $COMMON --methods $METHODS --seeds 0 1 2 --report-only
cp -f "$RUNS"/sweep.md "$RUNS"/sweep.json "$HERE"/ 2>/dev/null
collect
