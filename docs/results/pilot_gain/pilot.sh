#!/usr/bin/env bash
# Issue 28's pilot: 2 designs x 2 seeds x 3000 actions of PushGraspGain-v0 at the fast profile,
# compared by training-time figures only. Restartable: a finished run (model.zip) is skipped, a
# checkpointed one resumed. Two runs at a time, one torch thread each (a 2-core CPU).
#   A: zoo_configs/pushgrasp_dqn_fast.yml (gamma 0.5)      B: docs/results/pilot_gain/symmetry.yml (+ grasp_symmetry)
# Run from the repository root: nohup docs/results/pilot_gain/pilot.sh > runs/pilot_gain.log 2>&1 &
set -uo pipefail
cd "$(dirname "$0")/../../.."
SB3=.venv/bin/sb3-pushgrasp
run() {  # design config seed
    local dir="runs/pilot_gain/$1/seed_$3" resume=()
    [ -f "$dir/model.zip" ] && { echo "$dir finished"; return 0; }
    [ -d "$dir/checkpoints" ] && ls "$dir"/checkpoints/model_*_steps.zip > /dev/null 2>&1 && resume=(--resume)
    OMP_NUM_THREADS=1 nice -n 5 "$SB3" train --env PushGraspGain-v0 --config "$2" --seed "$3" --log-dir "$dir" \
        --checkpoint-every 250 --checkpoint-minutes 10 --progress-seconds 300 "${resume[@]}" > "$dir.log" 2>&1
    echo "$dir exit $?"
}
mkdir -p runs/pilot_gain/A runs/pilot_gain/B
for seed in 0 1; do
    run A zoo_configs/pushgrasp_dqn_fast.yml "$seed" &
    run B docs/results/pilot_gain/symmetry.yml "$seed" &
    wait
done
