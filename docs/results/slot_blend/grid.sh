#!/bin/bash
# Issue 46, items 2 and 3: training with the slot family in the blend (random 2, packed 1, slot 1 in
# 4), each run evaluated on the slot family, random, covering, gathering and the challenging suite
# (24 episodes a family). Stages (default: base memory):
#   base     PushGraspGain-v0 and GraspOnly-v0 with slot_blend.yml, into runs/slot_blend
#   memory   PushGraspGain-v0 with memory.yml (training_memory 2), into runs/slot_blend_memory
#   shear    PushGraspGain-v0 with shear.yml (memory.yml exploring with boundary-shear pushes),
#            into runs/slot_blend_shear
#   shearpush PushGraspGain-v0 with shear_push.yml (memory.yml whose memory push is the best untried
#            boundary-shear push, next-state values stored), into runs/slot_blend_shear_push; all of
#            SEEDS in one sweep, two runs side by side on one core each
#   access   PushGraspGain-v0 with access.yml (shear_push.yml exploring by rule access: grasps where
#            the open pads land on free space), into runs/slot_blend_access; as shearpush, all seeds
#            in one sweep
#   pads     PushGraspGain-v0 with pads.yml (access.yml whose memory grasps only where the open pads
#            land on free space), into runs/slot_blend_pads; as shearpush, all seeds in one sweep,
#            RUNS_AT_ONCE (2) side by side
#   grasponly GraspOnly-v0 with slot_blend.yml (as base), into runs/slot_blend_go; all seeds in
#            one sweep, two side by side (seed 0 is base's: SEEDS="1 2")
# SEEDS (default 0 1 2) picks the seeds. After each sweep the runs' small files are copied here
# (<env id>/seed_<s>, memory/, shear/, shear_push/, access/, pads/, grasp_only/<env id>/seed_<s>) with sweep.md. Restartable: finished runs and
# evaluations are reused, checkpointed runs resumed. From the repository root:
#   SEEDS="0" nohup nice -n 5 docs/results/slot_blend/grid.sh memory > runs/slot_blend.log 2>&1 &
cd "$(dirname "$0")/../../.."
HERE=docs/results/slot_blend
SCENES="--episodes 24 --scenarios slot random covering gathering challenging --progress-seconds 300"
collect() {  # RUNS DEST: the small files of every run under RUNS, into DEST
    for run in "$1"/*/seed_*; do
        [ -d "$run" ] || continue
        dest="$2/${run#"$1"/}"
        mkdir -p "$dest"
        cp -f "$run"/*.csv "$run"/*.json "$dest"/ 2>/dev/null
    done
    cp -f "$1"/sweep.md "$1"/sweep.json "$2"/ 2>/dev/null
}
stage() {  # STAGE SEED: one sweep
    case "$1" in
        base) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/slot_blend.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 1 --log-dir runs/slot_blend --methods PushGraspGain-v0 GraspOnly-v0 --seeds "$2" &&
              collect runs/slot_blend $HERE ;;
        memory) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/memory.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 2 --log-dir runs/slot_blend_memory --methods PushGraspGain-v0 --seeds "$2" &&
                collect runs/slot_blend_memory $HERE/memory ;;
        shear) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/shear.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 2 --log-dir runs/slot_blend_shear --methods PushGraspGain-v0 --seeds "$2" &&
               collect runs/slot_blend_shear $HERE/shear ;;
        shearpush) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/shear_push.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 1 --log-dir runs/slot_blend_shear_push --methods PushGraspGain-v0 --seeds $2 &&
               collect runs/slot_blend_shear_push $HERE/shear_push ;;
        access) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/access.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 1 --log-dir runs/slot_blend_access --methods PushGraspGain-v0 --seeds $2 &&
               collect runs/slot_blend_access $HERE/access ;;
        pads) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/pads.yml $SCENES --num-cpus ${RUNS_AT_ONCE:-2} \
                  --cpus-per-run 1 --log-dir runs/slot_blend_pads --methods PushGraspGain-v0 --seeds $2 &&
               collect runs/slot_blend_pads $HERE/pads ;;
        grasponly) .venv/bin/sb3-pushgrasp sweep --profile fast --config $HERE/slot_blend.yml $SCENES --num-cpus 2 \
                  --cpus-per-run 1 --log-dir runs/slot_blend_go --methods GraspOnly-v0 --seeds $2 &&
               collect runs/slot_blend_go $HERE/grasp_only ;;
        *) echo "unknown stage $1 (allowed: base, memory, shear, shearpush, access, pads, grasponly)"; exit 2 ;;
    esac
}
for name in "${@:-base memory}"; do
    for s in $name; do
        case "$s" in shearpush|access|pads|grasponly) stage "$s" "${SEEDS:-0 1 2}"; continue ;; esac
        for seed in ${SEEDS:-0 1 2}; do stage "$s" "$seed"; done
    done
done
