#!/bin/bash
# Issue 48, item 2: PushGraspGain-v0 with next_values: acted (acted.yml), seeds ${SEEDS:-0 1 2}, RUNS_AT_ONCE (2)
# runs side by side on one core each (the blend grid ran the exact rule two at a time); evaluated as that grid
# (random, covering, gathering: 50 episodes; the challenging suite: 60). Runs go to runs/acted (not in
# git); their small files come here (PushGraspGain-v0/seed_<s>) with sweep.md. Restartable: finished
# runs and evaluations are reused, checkpointed runs resumed. From the repository root:
#   nohup nice -n 5 docs/results/acted/grid.sh > runs/acted.log 2>&1 &
cd "$(dirname "$0")/../../.."
HERE=docs/results/acted
.venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/acted.yml --episodes 50 \
    --scenarios random covering gathering challenging --num-cpus ${RUNS_AT_ONCE:-2} --cpus-per-run 1 --log-dir runs/acted \
    --progress-seconds 300 --methods PushGraspGain-v0 --seeds ${SEEDS:-0 1 2}
for run in runs/acted/PushGraspGain-v0/seed_*; do
    [ -d "$run" ] || continue
    mkdir -p "$HERE/${run#runs/acted/}"
    cp -f "$run"/*.csv "$run"/*.json "$HERE/${run#runs/acted/}"/ 2>/dev/null
done
cp -f runs/acted/sweep.md runs/acted/sweep.json $HERE/ 2>/dev/null
