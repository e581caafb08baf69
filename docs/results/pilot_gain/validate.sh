#!/usr/bin/env bash
# Issue 28's training aids: each finished pilot run played greedily (through the failure memory) on
# `packed` scenes on seeds 1,500,000+, which no evaluation plays (evaluations use seeds
# 1,000,000 + seed + k, k < 100); the aids are chosen on training figures and on this, never on the
# evaluation families.
#   docs/results/pilot_gain/validate.sh [DESIGN ...]   (default: every design with finished runs)
# Writes, by the amended rule (results.md; the first rule's 20-scene validation_packed.json files
# are its first 20 scenes), <run>/validation_packed_60_<cpu>.json (60 scenes; <cpu>: avx512_bf16,
# avx512, amx or avx2, as float rounding and so the episodes differ between CPUs), copied next to
# this script; and on each CPU once the control: the shipped model (C's seed 1) in fp32 on the
# same 60 scenes, C/seed_1/validation_packed_60_<cpu>.json.
set -uo pipefail
cd "$(dirname "$0")/../../.."
HERE=docs/results/pilot_gain
PY=.venv/bin/python
if grep -qw amx_tile /proc/cpuinfo; then CPU=amx; elif grep -qw avx512_bf16 /proc/cpuinfo; then CPU=avx512_bf16
elif grep -qw avx512f /proc/cpuinfo; then CPU=avx512; else CPU=avx2; fi
evaluate() {  # model output episodes
    [ "$2" -nt "$1" ] && return 0
    OMP_NUM_THREADS=1 nice -n 5 .venv/bin/sb3-pushgrasp evaluate --model "$1" --scenario packed --episodes "$3" \
        --seed 500000 --output "$2" > "${2%.json}.log" 2>&1 || { echo "$1 failed: ${2%.json}.log"; return 1; }
}
summary() { grep -E "^(grasp success|completion|action efficiency|pushes per)" "$1" | tr -s ' ' | paste -sd ' '; }
control="$HERE/C/seed_1/validation_packed_60_$CPU.json"
mkdir -p runs/pilot_gain/control
(  # one control per CPU, also when two of these scripts run side by side (pilot.sh VALIDATE=1)
    flock 9
    if [ ! -f "$control" ]; then
        $PY "$HERE/fp32_copy.py" sb3_pushgrasp/models/pushgrasp_fast.zip runs/pilot_gain/control/model.zip
        evaluate runs/pilot_gain/control/model.zip "runs/pilot_gain/control/validation_packed_60_$CPU.json" 60 \
            && cp "runs/pilot_gain/control/validation_packed_60_$CPU.json" "$control" \
            && echo "control (shipped model, fp32, $CPU): $(summary "runs/pilot_gain/control/validation_packed_60_$CPU.log")"
    fi
) 9> runs/pilot_gain/control/lock
designs=("$@")
[ ${#designs[@]} -eq 0 ] && designs=($(ls runs/pilot_gain | grep -v control))
for design in "${designs[@]}"; do
    for model in runs/pilot_gain/"$design"/seed_*/model.zip; do
        [ -f "$model" ] || continue
        run=$(dirname "$model") kept="$HERE/$design/$(basename "$run")"
        mkdir -p "$kept"
        # named after the CPU in runs/ too: a file another CPU wrote is not taken for this one's
        evaluate "$model" "$run/validation_packed_60_$CPU.json" 60 && cp "$run/validation_packed_60_$CPU.json" "$kept/"
        echo "$run ($CPU, 60 scenes): $(summary "$run/validation_packed_60_$CPU.log")"
    done
done
