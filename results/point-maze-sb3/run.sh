#!/usr/bin/env bash
# SG PMM against uniform starts on Gymnasium-Robotics' PointMaze_Medium (goal fixed, sparse
# reward), SB3 PPO, 3 seeds each, 300,000 steps; one run at a time. Resumable: a finished run
# (its .done marker) is skipped, an unfinished one starts over.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PY:-.venv/bin/python}
STEPS=${STEPS:-300000}
OUT=results/point-maze-sb3
for seed in 0 1 2; do
  for method in sg-pmm ust; do
    run=$OUT/$method/seed_$seed
    [ -e "$run.done" ] && continue
    mkdir -p "$OUT/$method"
    flag=""
    [ "$method" = ust ] && flag="--uniform"
    $PY examples/sb3_point_maze.py --steps "$STEPS" --seed "$seed" --envs 8 \
      --eval-every 20000 --out "$run.csv" $flag
    touch "$run.done"
  done
done
