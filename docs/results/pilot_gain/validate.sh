#!/usr/bin/env bash
# Issue 28's training aids: each finished pilot run played greedily (through the failure memory) on
# 20 `packed` scenes on seeds 1,500,000-1,500,019, which no evaluation plays (evaluations use seeds
# 1,000,000 + seed + k, k < 100); written as <run>/validation_packed.json and copied next to this
# script. The aids are chosen on training figures and on this, never on the evaluation families.
#   docs/results/pilot_gain/validate.sh [DESIGN ...]   (default: every design with finished runs)
set -uo pipefail
cd "$(dirname "$0")/../../.."
HERE=docs/results/pilot_gain
designs=("$@")
[ ${#designs[@]} -eq 0 ] && designs=($(ls runs/pilot_gain))
for design in "${designs[@]}"; do
    for model in runs/pilot_gain/"$design"/seed_*/model.zip; do
        [ -f "$model" ] || continue
        run=$(dirname "$model") kept="$HERE/$design/$(basename "$run")"
        if [ ! "$run/validation_packed.json" -nt "$model" ]; then
            OMP_NUM_THREADS=1 nice -n 5 .venv/bin/sb3-pushgrasp evaluate --model "$model" --scenario packed --episodes 20 \
                --seed 500000 --output "$run/validation_packed.json" > "$run/validation_packed.log" 2>&1 || { echo "$run failed"; continue; }
        fi
        mkdir -p "$kept" && cp "$run/validation_packed.json" "$kept/"
        grep -E "^(grasp success|completion|action efficiency|pushes per)" "$run/validation_packed.log" | tr -s ' ' | paste -sd ' ' | sed "s|^|$run: |"
    done
done
