#!/usr/bin/env bash
# Redraw every figure and table of docs/results.md from the committed metrics.csv files.
#   results/make_docs.sh            everything, re-evaluating policies where checkpoints exist
#   results/make_docs.sh --tables   the reports and tables from the committed metrics alone (no
#                                   policy is run, no picture of a snapshot or evaluation is
#                                   redrawn); `git status docs/results` then shows any table
#                                   that no longer reproduces
set -euo pipefail
cd "$(dirname "$0")/.."
SC=${SC:-.venv/bin/startcurriculum}
if [ $# -gt 1 ]; then
  echo "make_docs.sh: too many arguments ($*); valid: none, or --tables" >&2; exit 2
fi
case "${1:-}" in
  "") TABLES_ONLY= ;;
  --tables) TABLES_ONLY=1 ;;
  *) echo "make_docs.sh: unknown argument '$1' (valid: none, or --tables)" >&2; exit 2 ;;
esac
finished() { compgen -G "results/$1/*/seed_*/done.json" > /dev/null; }
# True unless --tables: the steps that run the policies of local checkpoints or redraw the
# pictures of map snapshots and evaluations (slow, and not tables).
policies() { [ -z "$TABLES_ONLY" ]; }
# Written tables go through a temporary file: a step that fails leaves the committed one as it
# was (and stops the script), never an empty or cut file.
publish() { mv "$1.tmp" "$1"; }
trap 'rm -f docs/results/*/*.md.tmp' EXIT
for sweep in fig2a fig2b long goal-cell fig3 fig5a tpg-gains fig6a fig6a-1500 fig6b-reduced \
    fig8-reduced fig8-400 fig6b-250 point-cells; do
  if finished "$sweep"; then
    $SC report "results/$sweep" --out "docs/results/$sweep" --finished-only > /dev/null
  fi
done
# Fig. 5b: the asymmetric runs drawn next to their symmetric counterparts of fig5a.
if finished fig5b; then
  $SC report results/fig5b results/fig5a/{ust,sg-pmm,tpg-pmm,spcrl-pmm,rc} \
    --out docs/results/fig5b --finished-only > /dev/null
fi
# The generality study, per maze and across mazes. Its diagnostics table reads the runs' map
# snapshots, which git does not keep: without them (a fresh clone) the committed one stays.
if finished generality; then
  $SC maze report results/generality --out docs/results/generality > /dev/null
fi
# Fig. 1b/1c: the SG PMM run of fig2b, seed 0, after 1000 iterations (its snapshot is committed).
policies && $SC maps results/fig2b/sg-pmm/seed_0 --iteration 1000 --out docs/results/fig1_maps.png
# Fig. 6a, what 5 critic L-BFGS iterations cost against the paper's 25 (SG PMM, same seeds).
if compgen -G "results/critic-iters/*/seed_*/done.json" > /dev/null; then
  $SC report results/fig6a/sg-pmm results/critic-iters/sg-pmm-critic5 \
    --group-by trpo.critic_iters --label "SG PMM, critic_iters {critic_iters}" \
    --out docs/results/critic-iters --finished-only > /dev/null
fi
# Fig. 6a, cell by cell: each run's policy at iteration 500 from every free cell, twice. It
# needs the runs' checkpoints, which git does not keep: without them the committed ones stay.
for run in rc/seed_0 rc/seed_1 spcrl-pmm/seed_1 sagg-riac/seed_0 sagg-riac/seed_1 asp/seed_0 asp/seed_1 \
    asp-rc/seed_0 asp-rc/seed_1; do
  if policies && [ -f "results/fig6a/$run/checkpoint.pt" ]; then
    $SC evaluate "results/fig6a/$run" --rollouts 2 \
      --out "docs/results/fig6a/evaluation/${run/\/seed_/_seed_}" > /dev/null
  fi
done
# Fig. 6b reduced, cell by cell: each final policy once from every free cell (same caveat).
for run in ust/seed_0 ust/seed_1 sg-pmm/seed_0 sg-pmm/seed_1; do
  if policies && [ -f "results/fig6b-reduced/$run/checkpoint.pt" ]; then
    $SC evaluate "results/fig6b-reduced/$run" --rollouts 1 \
      --out "docs/results/fig6b-reduced/evaluation/${run/\/seed_/_seed_}" > /dev/null
  fi
done
# Fig. 6a, ASP: where Alice stops and what Bob does there (needs the runs' checkpoints too).
if policies && [ -f results/fig6a/asp/seed_0/checkpoint.pt ] && [ -f results/fig6a/asp/seed_1/checkpoint.pt ]; then
  {
    echo "# ASP in fig6a: where Alice stops at iteration 500"
    echo
    echo 'Written by `python results/probe_asp.py results/fig6a/asp/seed_0 results/fig6a/asp/seed_1` (needs the runs'"'"' checkpoints; `results/make_docs.sh` reruns it where they exist).'
    .venv/bin/python results/probe_asp.py results/fig6a/asp/seed_0 results/fig6a/asp/seed_1
  } > docs/results/fig6a/asp_probe.md.tmp
  publish docs/results/fig6a/asp_probe.md
fi
# Fig. 6a, every run's largest fall of evaluation success (from the committed metrics alone).
{
  echo "# Fig. 6a at 500 iterations: each run's largest fall of evaluation success"
  echo
  echo 'Written by `python results/curve_drops.py results/fig6a/*/seed_*` from the runs'"'"' metrics.csv.'
  echo
  .venv/bin/python results/curve_drops.py results/fig6a/*/seed_*
} > docs/results/fig6a/curve_drops.md.tmp
publish docs/results/fig6a/curve_drops.md
# Fig. 6a at 1,500 iterations: the policies from every free cell (the checkpoints stay on the
# training machine), and where SG PMM's frontier stood every 100 iterations.
for run in sg-pmm/seed_0 sg-pmm/seed_1 rc/seed_0 rc/seed_1 tpg-pmm-0.2/seed_0 tpg-pmm-0.2/seed_1 \
  tpg-pmm-1.0/seed_0 tpg-pmm-1.0/seed_1; do
  if policies && [ -f "results/fig6a-1500/$run/checkpoint.pt" ] && [ -f "results/fig6a-1500/$run/done.json" ]; then
    $SC evaluate "results/fig6a-1500/$run" --rollouts 2 \
      --out "docs/results/fig6a-1500/evaluation/${run/\/seed_/_seed_}" > /dev/null
  fi
done
# Each committed evaluation split at the corner (from the .npz files alone)...
if compgen -G "docs/results/fig6a-1500/evaluation/*/*.npz" > /dev/null; then {
  echo "# Fig. 6a at 1,500 iterations: success on each side of the bottom-right corner"
  echo
  echo 'Written by `python results/frontier_maps.py docs/results/fig6a-1500/evaluation/*/*.npz` from the committed cell-by-cell evaluations. The corner lies 94–96 cells along the free path from the goal; 400 free cells lie within 94, 128 beyond. Where the PMM frontier stood: `frontier_maps.md`.'
  echo
  .venv/bin/python results/frontier_maps.py docs/results/fig6a-1500/evaluation/*/*.npz
} > docs/results/fig6a-1500/frontier.md.tmp
  publish docs/results/fig6a-1500/frontier.md
fi
# ...and SG PMM's map every 100 iterations, where the maps are (they stay on the training machine).
if compgen -G "results/fig6a-1500/sg-pmm/seed_0/maps/iter_*.npz" > /dev/null \
    && compgen -G "results/fig6a-1500/sg-pmm/seed_1/maps/iter_*.npz" > /dev/null; then
  {
    echo "# Fig. 6a at 1,500 iterations: where SG PMM's frontier stood, each side of the bottom-right corner"
    echo
    echo 'Written by `python results/frontier_maps.py results/fig6a-1500/sg-pmm/seed_0 results/fig6a-1500/sg-pmm/seed_1` (the maps stay on the training machine; `results/make_docs.sh` reruns it where they exist). The corner lies 94–96 cells along the free path from the goal; 400 free cells lie within 94, 128 beyond.'
    echo
    .venv/bin/python results/frontier_maps.py results/fig6a-1500/sg-pmm/seed_0 \
      results/fig6a-1500/sg-pmm/seed_1
  } > docs/results/fig6a-1500/frontier_maps.md.tmp
  publish docs/results/fig6a-1500/frontier_maps.md
fi
# Where the key-insertion curricula draw their starts, in the lock or above it (fig8-400's map
# snapshots, where every run has them: they stay on the training machine).
all_maps() {
  local run
  for run in results/"$1"/*/seed_*/; do
    compgen -G "${run}maps/iter_*.npz" > /dev/null || return 1
  done
}
if finished fig8-400 && all_maps fig8-400; then
  .venv/bin/python results/key_selection.py results/fig8-400 \
    --out docs/results/fig8-400/selection_in_lock.md > /dev/null
fi
# Our PMM option: unvisited cells keep their value (SG PMM on fig6a's settings, 2 seeds × 500).
if compgen -G "results/pmm-unvisited/*/seed_*/done.json" > /dev/null; then
  $SC report results/fig6a/sg-pmm results/pmm-unvisited/sg-pmm-keep \
    --out docs/results/pmm-unvisited --finished-only > /dev/null
fi
for seed in 0 1; do
  if policies && [ -f "results/pmm-unvisited/sg-pmm-keep/seed_$seed/checkpoint.pt" ]; then
    $SC evaluate "results/pmm-unvisited/sg-pmm-keep/seed_$seed" --rollouts 2 \
      --out "docs/results/pmm-unvisited/evaluation/sg-pmm-keep_seed_$seed" > /dev/null
  fi
done
# The start-curriculum benchmark's tuning, test, newer-methods and lakes sets (docs/benchmark.md).
for sweep in benchmark-tuning benchmark-test benchmark-newer benchmark-frozen benchmark-adaptive \
    benchmark-causes; do
  if finished "$sweep"; then
    $SC maze report "results/$sweep" --out "docs/results/$sweep" > /dev/null
  fi
done
# How far each run fell below its running peak (docs/benchmark.md), from the metrics alone.
for sweep in benchmark-tuning benchmark-test benchmark-causes; do
  if finished "$sweep"; then
    .venv/bin/python results/forgetting.py "results/$sweep" > "docs/results/$sweep/forgetting.md.tmp"
    publish "docs/results/$sweep/forgetting.md"
  fi
done
# The point maze: the benchmark's two points, the factor study and footnote 3 (SG PMN).
if finished benchmark-point; then
  $SC report results/benchmark-point --out docs/results/benchmark-point --finished-only > /dev/null
fi
if finished point-factors; then
  $SC report results/point-factors --out docs/results/point-factors --finished-only \
    --group-by task_options.cell_size,performance_options.unvisited,selector_options.half_one_sided,task_options.goal_tolerance,task_options.horizon_terminal,trpo.batch_size \
    > /dev/null
fi
if finished point-pmn; then
  $SC report results/point-factors/sg-pmm results/point-factors/rc results/point-pmn \
    --out docs/results/point-pmn --finished-only > /dev/null
fi
# The point maze's two hand-kept tables of the docs (docs/results.md's factor study,
# docs/benchmark.md's point G-maze) from the committed metrics; the docs copy them.
if finished point-factors; then
  .venv/bin/python results/point_factors.py > docs/results/point-factors/factors.md.tmp
  publish docs/results/point-factors/factors.md
fi
if finished benchmark-point; then
  .venv/bin/python results/point_benchmark.py > docs/results/benchmark-point/table.md.tmp
  publish docs/results/benchmark-point/table.md
fi
# Every committed per-start evaluation drawn again from its .npz (no checkpoint needed), so that
# the pictures follow the report's drawing (cells in the task's units) on a fresh clone too.
for npz in docs/results/*/evaluation/*/*.npz; do
  policies && [ -f "$npz" ] || continue
  sweep=$(basename "$(dirname "$(dirname "$(dirname "$npz")")")")
  name=$(basename "$(dirname "$npz")")
  run="results/$sweep/${name/_seed_//seed_}"
  if [ -d "$run" ]; then
    $SC evaluate "$run" --redraw "$npz" > /dev/null
  fi
done
