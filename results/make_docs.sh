#!/usr/bin/env bash
# Redraw every figure and table of docs/results.md from the committed metrics.csv files.
set -euo pipefail
cd "$(dirname "$0")/.."
SC=${SC:-.venv/bin/startcurriculum}
for sweep in fig2a fig2b long goal-cell; do
  if [ -d "results/$sweep" ]; then
    $SC report "results/$sweep" --out "docs/results/$sweep" > /dev/null
  fi
done
# Fig. 1b/1c: the SG PMM run of fig2b, seed 0, after 1000 iterations (its snapshot is committed).
$SC maps results/fig2b/sg-pmm/seed_0 --iteration 1000 --out docs/results/fig1_maps.png
