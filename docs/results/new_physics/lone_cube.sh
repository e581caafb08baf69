#!/bin/bash
# Every finished run of a sweep folder (default runs/sweep) on one cube alone on the table (5 greedy
# episodes of at most 5 actions), written as <folder>/<env id>/seed_<s>/evaluation_lone_cube.json
# (collect.py copies it):
#   docs/results/new_physics/lone_cube.sh [runs/sweep]
cd "$(dirname "$0")/../../.."
for model in "${1:-runs/sweep}"/*/seed_*/model.zip; do
  run=$(dirname "$model")
  [ "$run/evaluation_lone_cube.json" -nt "$model" ] && continue
  .venv/bin/sb3-pushgrasp evaluate --model "$model" --scenario docs/results/new_physics/lone_cube.txt \
    --episodes 5 --output "$run/evaluation_lone_cube.json" | grep -E "^(grasp success|completion|pushes per)" \
    | tr -s ' ' | paste -sd ' ' | sed "s|^|$run: |"
done
