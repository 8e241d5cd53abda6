"""The point G-maze's benchmark table (docs/benchmark.md, "The point G-maze"): final success
(the mean of the last 3 evaluations) and AUC to iteration 500 per method, with each method's
difference from UST by the percentile bootstrap and P(AUC > UST's), and the Gaussian policy's
entropy at iteration 500 (the ``entropy`` column of ``metrics.csv``).

    .venv/bin/python results/point_benchmark.py

UST and SG PMM (and RC, for comparison) come from ``results/fig6a-1500``'s runs cut at
iteration 500: ``benchmark-point``'s own UST and SG PMM runs (seeds 0–2) replay those runs'
first 500 iterations row for row, so the longer sweep gives them 5 seeds. The curricula with a
uniform share come from ``results/benchmark-point`` (the default, ε = 0.5) and
``results/benchmark-point-share`` (other shares, trained with ``train --from``), every finished
run found there; UST with its action noise held fixed comes from ``results/point-noise``;
SG PMM and the default on map cells of 0.5 instead of 0.25 from ``results/point-factors`` and
``results/point-cells``.
Brackets over fewer than 5 runs on either side are the bootstrap's spread,
not a confidence interval, and are marked † (so is a P from so few runs).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from startcurriculum.report.groups import final_success
from startcurriculum.report.stats import (
    area_under_curve,
    bootstrap_difference_ci,
    is_confidence_interval,
    probability_of_improvement,
)

ROOT = Path(__file__).resolve().parent
ITERATIONS = 500
#: (label, run directories' parent)
METHODS = [
    ("UST", ROOT / "fig6a-1500" / "ust"),
    ("SG PMM (the paper's)", ROOT / "fig6a-1500" / "sg-pmm"),
    ("RC (the paper's baseline)", ROOT / "fig6a-1500" / "rc"),
    ("SG PMM +0.5 UST (the default)", ROOT / "benchmark-point" / "sg-pmm-u0.5"),
    ("SG PMM +0.25 UST", ROOT / "benchmark-point-share" / "sg-pmm-u0.25"),
    ("UST, σ held at 1 (`--no-learn-std`)", ROOT / "point-noise" / "ust-fixed-std"),
    ("SG PMM, cells 0.5 (`point-factors`)", ROOT / "point-factors" / "sg-pmm-cell0.5"),
    ("SG PMM +0.5 UST, cells 0.5 (`point-cells`)", ROOT / "point-cells" / "sg-pmm-u0.5-cell0.5"),
]


def curve(run: Path) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The run's (iterations, success) up to ITERATIONS and its policy's entropy at
    ITERATIONS, or None if it has not got there."""
    with (run / "metrics.csv").open() as handle:
        rows = [row for row in csv.DictReader(handle) if int(row["iteration"]) <= ITERATIONS]
    iterations = np.array([int(row["iteration"]) for row in rows])
    if iterations.size == 0 or iterations[-1] != ITERATIONS:
        return None
    success = np.array([float(row["success_rate"]) for row in rows])
    return iterations, success, float(rows[-1]["entropy"])


def scores(parent: Path) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
    """Seeds, final successes, AUCs and policy entropies of the runs under ``parent`` that
    reached ITERATIONS."""
    seeds, final, auc, entropy = [], [], [], []
    for run in sorted(parent.glob("seed_*"), key=lambda path: int(path.name.split("_")[1])):
        found = curve(run) if (run / "metrics.csv").exists() else None
        if found is None:
            continue
        iterations, success, last_entropy = found
        seeds.append(int(run.name.split("_")[1]))
        final.append(float(final_success(success[None, :])[0]))
        auc.append(area_under_curve(iterations, success))
        entropy.append(last_entropy)
    return seeds, np.array(final), np.array(auc), np.array(entropy)


def bracket(a: np.ndarray, b: np.ndarray) -> str:
    low, high = bootstrap_difference_ci(a, b)
    dagger = "" if is_confidence_interval(min(a.size, b.size)) else " †"
    return f"{a.mean() - b.mean():+.3f} [{low:+.3f}, {high:+.3f}]{dagger}"


def main() -> int:
    print(
        "| method | seeds | final success per seed | final, mean | AUC, mean (range) "
        "| Δ final vs UST | Δ AUC vs UST | P(AUC > UST) | policy entropy at 500 (range) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    reference: tuple[np.ndarray, np.ndarray] | None = None
    for label, parent in METHODS:
        seeds, final, auc, entropy = scores(parent)
        if not seeds:
            if reference is None:
                print(f"error: no UST run under {parent} reached {ITERATIONS}", file=sys.stderr)
                return 1
            print(f"skipped {label}: no run under {parent} reached {ITERATIONS}", file=sys.stderr)
            continue
        row = (
            f"| {label} | {len(seeds)} ({', '.join(map(str, seeds))}) "
            f"| {', '.join(f'{value:.3f}' for value in final)} | {final.mean():.3f} "
            f"| {auc.mean():.3f} ({auc.min():.3f}–{auc.max():.3f}) "
        )
        spread = f"| {entropy.mean():.2f} ({entropy.min():.2f}–{entropy.max():.2f}) |"
        if reference is None:
            reference = (final, auc)
            print(row + "| – | – | – " + spread)
            continue
        p, _, _ = probability_of_improvement([auc], [reference[1]])
        few = "" if is_confidence_interval(min(auc.size, reference[1].size)) else " †"
        print(
            row
            + f"| {bracket(final, reference[0])} | {bracket(auc, reference[1])} | {p:.2f}{few} "
            + spread
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
