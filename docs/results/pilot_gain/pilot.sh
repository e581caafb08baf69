#!/usr/bin/env bash
# Issue 28's pilot: designs x 2 seeds x 3000 actions of PushGraspGain-v0 at the fast profile,
# compared by training-time figures only. Restartable: a finished run (model.zip) is skipped, a
# checkpointed one resumed. Two runs at a time, one torch thread each (a 2-core CPU). A finished
# run's small files (actions.csv, monitor.csv, run.json, its log) are copied next to this script,
# to be committed; the checkpoints stay in runs/.
#   A: object.yml (the fast profile, gamma 0.5, exploration "object"; the zoo config before the pilot chose C)
#   C: beside.yml (A with exploration "beside"; chosen, the zoo config's)
#   on C, each one training aid: B: symmetry.yml (+ grasp_symmetry)  D: surprise.yml (+ surprise_replay)
#   E: grasp_first.yml (+ grasp_first 500)  F: packed_blend.yml (on scenes "random:3,packed:1")
# Run from the repository root: nohup docs/results/pilot_gain/pilot.sh [DESIGN ...] > runs/pilot_gain.log 2>&1 &
# (default designs: A C; seeds 0 1, or SEEDS="0" for one of them). THREADS=2 runs one design at a
# time on 2 torch threads with --env-process (the env in a worker process, the same training), for
# a run that must finish sooner than two side by side would. VALIDATE=1 plays each finished run's
# validation (validate.sh DESIGN, log runs/pilot_gain/DESIGN/validate.log) as soon as it is done
set -uo pipefail
cd "$(dirname "$0")/../../.."
SB3=.venv/bin/sb3-pushgrasp
HERE=docs/results/pilot_gain
config_of() {
    case "$1" in
        A) echo "$HERE/object.yml" ;;
        B) echo "$HERE/symmetry.yml" ;;
        C) echo "$HERE/beside.yml" ;;
        D) echo "$HERE/surprise.yml" ;;
        E) echo "$HERE/grasp_first.yml" ;;
        F) echo "$HERE/packed_blend.yml" ;;
        *) echo "unknown design $1 (allowed: A B C D E F)" >&2; return 1 ;;
    esac
}
run() {  # design seed
    local dir="runs/pilot_gain/$1/seed_$2" kept="$HERE/$1/seed_$2" resume=() config
    config=$(config_of "$1") || return 1
    if [ ! -f "$dir/model.zip" ]; then
        mkdir -p "$dir"
        ls "$dir"/checkpoints/model_*_steps.zip > /dev/null 2>&1 && resume=(--resume)
        [ "${THREADS:-1}" -gt 1 ] && resume+=(--env-process)
        OMP_NUM_THREADS=${THREADS:-1} nice -n 5 "$SB3" train --env PushGraspGain-v0 --config "$config" --seed "$2" \
            --log-dir "$dir" --checkpoint-every 250 --checkpoint-minutes 10 --progress-seconds 300 "${resume[@]}" \
            >> "$dir.log" 2>&1
        echo "$dir exit $?"
    fi
    [ -f "$dir/model.zip" ] && mkdir -p "$kept" && cp "$dir"/{actions.csv,monitor.csv,run.json} "$dir.log" "$kept/" \
        && { [ "${VALIDATE:-0}" != 1 ] || "$HERE/validate.sh" "$1" >> "runs/pilot_gain/$1/validate.log" 2>&1; }
}
designs=("$@")
[ ${#designs[@]} -eq 0 ] && designs=(A C)
for seed in ${SEEDS:-0 1}; do
    if [ "${THREADS:-1}" -gt 1 ]; then
        for design in "${designs[@]}"; do run "$design" "$seed"; done
    else
        for design in "${designs[@]}"; do run "$design" "$seed" & done
        wait
    fi
done
