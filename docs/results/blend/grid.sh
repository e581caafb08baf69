#!/bin/bash
# Issues 28 and 29 on the blend of training scenes (random 3 in 4, packed 1 in 4: pilot aid F, kept):
# the project's method (PushGraspGain-v0, design C + F) and the paper's four methods trained the same
# way (blend_fp32.yml beside this script; 3000 actions), each evaluated on random, covering and
# gathering scenes (50 episodes each), the challenging suite (60) and the lone cube. Runs go to
# runs/blend/<env id>/seed_<s>; after every stage their small files are copied next to this script
# (collect.py) with the training figures (figures.py), the report (sweep.md) and issue 29's calls
# (claims.py), and the tables of docs/paper_claims.md refreshed (document.py). Restartable:
# finished runs and evaluations are reused, checkpointed runs resumed, and on a fresh checkout the
# runs whose model.zip is committed here are restored first. From the repository root:
#   nohup nice -n 5 docs/results/blend/grid.sh [STAGE ...] > runs/blend.log 2>&1 &
# Stages (default: all, in this order):
#   method     PushGraspGain-v0 seeds 0-2; seed 0 is pilot aid F's seed 0 (its model is in git under
#              docs/results/pilot_gain/F/seed_0), restored into runs/pilot_gain and linked, not retrained
#   grasponly  GraspOnly-v0 seeds 0-2 (issue 28's 30-point comparison)
#   paper      the paper's other three methods, seeds 0-2
#   more       seeds 3 and 4 of PushGrasp-v0, GraspOnly-v0 and the project's method (the calls against
#              the method need its seeds as much as theirs)
#   tableone   Table I (scattered, the paper's scenes, and packed) with the shipped model and with the
#              best finished seed, by training metrics (sb3-pushgrasp ship), of PushGrasp-v0 and grasp only
#   report     the tables of everything finished (sweep.md)
cd "$(dirname "$0")/../../.."
HERE=docs/results/blend
RUNS=runs/blend
PILOT=docs/results/pilot_gain/F/seed_0
COMMON="--profile fast --config $HERE/blend_fp32.yml --episodes 50 --scenarios random covering gathering challenging --num-cpus 2 --cpus-per-run 1 --log-dir $RUNS --progress-seconds 300"
ALL="PushGraspGain-v0 GraspOnly-v0 PushGrasp-v0 PushGraspSingleView-v0 PushGraspSingleReward-v0"

restore_run() {  # FILES EVALUATIONS RUN: a committed model and its files into RUN, with the evaluations
    # of that very model collected in EVALUATIONS (touched: newer than the model, so reused)
    mkdir -p "$3" && cp "$1"/{model.zip,actions.csv,monitor.csv,run.json} "$3/"
    for found in "$2"/evaluation_*.json; do
        [ -f "$found" ] && cp "$found" "$3/" && touch "$3/$(basename "$found")"
    done
}
link_pilot() {  # aid F's seed 0 as the method's seed 0 (restored from git on a fresh checkout)
    local source=runs/pilot_gain/F/seed_0
    [ -e "$RUNS/PushGraspGain-v0/seed_0" ] && return
    [ -f "$source/model.zip" ] || restore_run "$PILOT" "$HERE/PushGraspGain-v0/seed_0" "$source"
    mkdir -p "$RUNS/PushGraspGain-v0" && ln -s "$(realpath "$source")" "$RUNS/PushGraspGain-v0/seed_0"
}
restore_committed() {  # a fresh checkout: runs whose model is committed here come back into $RUNS
    local model run
    for model in "$HERE"/*/seed_*/model.zip; do
        [ -f "$model" ] || continue
        run="$RUNS/${model#"$HERE"/}" && run="${run%/model.zip}"
        [ -e "$run/model.zip" ] || restore_run "$(dirname "$model")" "$(dirname "$model")" "$run"
    done
}
finish_stage() {  # lone cube, copies, training figures, report
    docs/results/new_physics/lone_cube.sh "$RUNS"
    .venv/bin/python docs/results/new_physics/collect.py "$RUNS" "$HERE" > /dev/null
    .venv/bin/python "$HERE/figures.py" > /dev/null
    .venv/bin/python "$HERE/claims.py" > /dev/null
    .venv/bin/sb3-pushgrasp sweep $COMMON --methods $ALL --seeds 0 1 2 3 4 --report-only > /dev/null \
        && cp "$RUNS/sweep.md" "$HERE/sweep.md"
    .venv/bin/python "$HERE/document.py"  # the tables of docs/paper_claims.md
}
best_seed() {  # ENV_ID: the seed that sb3-pushgrasp ship would pick among the finished runs of ENV_ID
    .venv/bin/python -c "import sys; from sb3_pushgrasp.experiments.ship import choose_run
print(choose_run(sys.argv[2:], sys.argv[1])[0]['seed'])" "$1" $(dirname "$RUNS/$1"/seed_*/model.zip)
}
table_fresh() {  # OUTPUT MODEL: OUTPUT is of MODEL: newer than it, or committed unchanged (a committed table
    # is of the committed model, which a new checkout makes newer than it: restore_run copies a run's model
    # afresh, and git writes the shipped model, under sb3_pushgrasp/, after docs/)
    [ "$1" -nt "$2" ] || { git ls-files --error-unmatch "$1" > /dev/null 2>&1 && git diff --quiet -- "$1"; }
}
table_one() {  # both arrangements for the shipped model and each method's best seed; finished tables kept
    local arrangement infix env_id seed model output
    for arrangement in scattered packed; do
        infix=_ && [ "$arrangement" = packed ] && infix=_packed_
        for env_id in shipped PushGrasp-v0 GraspOnly-v0; do
            if [ "$env_id" = shipped ]; then model=sb3_pushgrasp/models/pushgrasp_fast.zip && output=shipped
            else seed=$(best_seed "$env_id") || return 1
                model=$RUNS/$env_id/seed_$seed/model.zip && output=${env_id}_seed_$seed; fi
            output=$HERE/table_I$infix$output.json
            table_fresh "$output" "$model" || .venv/bin/sb3-pushgrasp generalization --model "$model" \
                --arrangement "$arrangement" --output "$output" > /dev/null || return 1
        done
    done
    .venv/bin/python "$HERE/table_one.py" > /dev/null
}
stage() {
    case "$1" in
        # seeds 1 and 2 first: their training shares the machine with the evaluation of seed 0
        method) .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGraspGain-v0 --seeds 1 2 0 ;;
        grasponly) .venv/bin/sb3-pushgrasp sweep $COMMON --methods GraspOnly-v0 --seeds 0 1 2 ;;
        paper) .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGrasp-v0 PushGraspSingleView-v0 \
                   PushGraspSingleReward-v0 --seeds 0 1 2 ;;
        more) .venv/bin/sb3-pushgrasp sweep $COMMON --methods PushGrasp-v0 GraspOnly-v0 PushGraspGain-v0 \
                  --seeds 3 4 ;;
        tableone) table_one ;;
        report) ;;
        *) echo "unknown stage $1 (allowed: method grasponly paper more tableone report)" >&2; return 1 ;;
    esac && finish_stage
}
while pgrep -f "sb3-pushgrasp (sweep|train|evaluate)|pilot_gain/pilot.sh" > /dev/null; do sleep 60; done  # the machine to itself
restore_committed
link_pilot  # the method's seed 0, which every stage's report and calls count
stages=("$@")
[ ${#stages[@]} -eq 0 ] && stages=(method grasponly paper more tableone report)
for name in "${stages[@]}"; do stage "$name" || exit 1; done
