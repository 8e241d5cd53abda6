#!/usr/bin/env bash
# The paper's §5.1 experiments at this project's budget; every command is resumable:
# rerun this script after any interruption and it continues where it stopped.
set -euo pipefail
cd "$(dirname "$0")/.."
SC=${SC:-.venv/bin/startcurriculum}
$SC reproduce fig2a --seeds 5 --iterations 2000 --workers 2 --out results/fig2a --resume --no-progress
# fig2b's "SG" is fig2a's "SG" (same config and seeds; runs are deterministic): reuse it.
if [ ! -e results/fig2b/sg ]; then
  mkdir -p results/fig2b
  cp -r results/fig2a/sg results/fig2b/sg
fi
$SC reproduce fig2b --seeds 5 --iterations 2000 --workers 2 --out results/fig2b --resume --no-progress
$SC reproduce long --seeds 2 --iterations 5000 --workers 2 --out results/long --resume --no-progress
# Our ablation of the goal-cell artifact (docs/settings.md); its "sg-pmm" is fig2b's.
if [ ! -e results/goal-cell/sg-pmm ]; then
  mkdir -p results/goal-cell
  cp -r results/fig2b/sg-pmm results/goal-cell/sg-pmm
fi
$SC reproduce goal-cell --seeds 5 --iterations 2000 --workers 2 --out results/goal-cell --resume --no-progress
# §5.2 (issue 4): the continuous maze. Three seeds of every method first, then the
# fourth and fifth, so that an interrupted budget still leaves every method comparable.
# fig5a's "ust" and "sg-pmm" are fig3's (same config and seeds): reuse them.
for seeds in 3 5; do
  $SC reproduce fig3 --seeds $seeds --iterations 2000 --workers 2 --out results/fig3 --resume --no-progress
  for method in ust sg-pmm; do
    for ((k = 0; k < seeds; k++)); do
      if [ ! -e results/fig5a/$method/seed_$k ]; then
        mkdir -p results/fig5a/$method
        cp -r results/fig3/$method/seed_$k results/fig5a/$method/seed_$k
      fi
    done
  done
  $SC reproduce fig5a --seeds $seeds --iterations 2000 --workers 2 --out results/fig5a --resume --no-progress
  $SC reproduce fig5b --seeds $seeds --iterations 2000 --workers 2 --out results/fig5b --resume --no-progress
done
# Our ablation of TPG's positive-gain mask (docs/results.md); its "tpg-pmm" is fig5a's.
for ((k = 0; k < 5; k++)); do
  if [ ! -e results/tpg-gains/tpg-pmm/seed_$k ]; then
    mkdir -p results/tpg-gains/tpg-pmm
    cp -r results/fig5a/tpg-pmm/seed_$k results/tpg-gains/tpg-pmm/seed_$k
  fi
done
$SC reproduce tpg-gains --seeds 5 --iterations 2000 --workers 2 --out results/tpg-gains --resume --no-progress
# Beyond the paper (issue 15): where the curricula help, over 12 generated discrete mazes.
$SC reproduce generality --seeds 3 --iterations 1000 --workers 2 --out results/generality --resume --no-progress
# §5.2.5, §5.2.6 and §5.3 on MuJoCo at reduced budgets (docs/results.md gives them and the
# paper's cost): the point mass, the ant (UST against SG PMM) and the key insertion.
$SC reproduce fig6a --seeds 2 --iterations 500 --workers 2 --out results/fig6a --resume --no-progress
$SC reproduce fig6b-reduced --seeds 2 --iterations 80 --workers 2 --out results/fig6b-reduced --resume --no-progress
$SC reproduce fig8-reduced --seeds 2 --iterations 200 --workers 2 --out results/fig8-reduced --resume --no-progress
