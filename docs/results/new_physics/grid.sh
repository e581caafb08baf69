#!/bin/bash
# Issue 12's grid on the new physics: the four methods at seed 0, then seeds 1 and 2 of PushGrasp-v0
# and GraspOnly-v0 (the issue asks three seeds of these), then seed 1 of the other two, then the
# tables of everything finished and each run on a lone cube (lone_cube.sh); then, beyond the paper, PushGrasp-v0 with halved push rewards
# (half_push_reward.yml) at seeds 0-2 into runs/sweep_half_push; then seed 2 of single view and
# single reward, and the tables again. Finished runs and
# evaluations are reused and checkpointed runs resumed, so it can be started again at any point:
#   nohup nice -n 5 docs/results/new_physics/grid.sh > runs/grid.log 2>&1 &
cd "$(dirname "$0")/../../.."
COMMON="--profile fast --episodes 50 --scenarios random covering gathering challenging --num-cpus 2 --cpus-per-run 1 --log-dir runs/sweep --progress-seconds 300"
while pgrep -f "sb3-pushgrasp sweep" > /dev/null; do sleep 30; done  # one sweep at a time
.venv/bin/sb3-pushgrasp sweep $COMMON --seeds 0
.venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGrasp-v0 GraspOnly-v0 --seeds 1 2
.venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGraspSingleView-v0 PushGraspSingleReward-v0 --seeds 1
.venv/bin/sb3-pushgrasp sweep $COMMON --seeds 0 1 2 --report-only
docs/results/new_physics/lone_cube.sh
.venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGrasp-v0 --seeds 0 1 2 \
    --config docs/results/new_physics/half_push_reward.yml --log-dir runs/sweep_half_push
# Then more seeds where the machine allows: seed 2 of single view and single reward (the issue asks at least 2).
.venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGraspSingleView-v0 PushGraspSingleReward-v0 --seeds 2
.venv/bin/sb3-pushgrasp sweep $COMMON --seeds 0 1 2 --report-only
