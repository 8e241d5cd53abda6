"""The point G-maze's factor study (docs/results.md, "Why RC beats SG here"): per setting,
SG PMM's and RC's final success and AUC to iteration 500, when each seed's evaluation first
reaches 0.75, SG PMM's map coverage at iteration 100 and how fast its map grew from
iteration 50 to 150 (cells with J > 0 gained per curriculum update, and the area they
cover), and the gap SG PMM − RC in AUC under the same setting (RC's baseline runs where the
factor does not touch RC).

    .venv/bin/python results/point_factors.py [--threshold 0.75]

Reads ``results/point-factors/<method>/seed_*/metrics.csv`` (committed; runs that have not
reached iteration 500 are left out and counted). A gap's bracket is the percentile
bootstrap of the difference of means; over fewer than 5 runs on either side it is the
bootstrap's spread, not a confidence interval, and is marked †. Under the success radius
1.0 both methods are scored at that radius, an easier test, so only their gap compares with
the other rows, not their success.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from functools import cache
from pathlib import Path

import numpy as np
from point_benchmark import ITERATIONS, bracket, curve

from startcurriculum.envs.registry import make_task
from startcurriculum.report.groups import final_success
from startcurriculum.report.stats import area_under_curve

STUDY = Path(__file__).resolve().parent / "point-factors"
#: RC's runs under the paper's settings: the gap's other side where a factor has no RC variant
RC_BASELINE = "rc"
#: (factor, SG PMM's directory, RC's variant's directory, or None where the factor does not
#: touch RC)
FACTORS = [
    ("the paper's settings (baseline)", "sg-pmm", RC_BASELINE),
    ("PMM cell size 0.5 (SG's probe step with it)", "sg-pmm-cell0.5", None),
    ("unvisited cells keep their value", "sg-pmm-keep", None),
    ("SG's one-sided differences without the ½", "sg-pmm-full-one-sided", None),
    ("success radius 1.0 (scored at 1.0)", "sg-pmm-tol1.0", "rc-tol1.0"),
    ("horizon bootstrapped at T", "sg-pmm-bootstrap", "rc-bootstrap"),
    ("batch 10,000", "sg-pmm-batch10k", "rc-batch10k"),
]
#: the stretch of training over which the map's growth is measured
GROWTH_FROM, GROWTH_TO = 50, 150


class Runs:
    """The finished runs of one directory: seeds, final success, AUC, first crossing of the
    threshold (None where never), and the map's coverage at iteration 100 (None without a
    map)."""

    def __init__(self, name: str, threshold: float) -> None:
        self.name = name
        self.seeds: list[int] = []
        self.unfinished = 0
        final, auc = [], []
        self.first: list[int | None] = []
        self.coverage: list[float | None] = []
        self.growth: list[tuple[float, float] | None] = []
        for run in sorted((STUDY / name).glob("seed_*"), key=lambda p: int(p.name[5:])):
            found = curve(run) if (run / "metrics.csv").exists() else None
            if found is None:
                self.unfinished += 1
                continue
            iterations, success, _ = found
            self.seeds.append(int(run.name[5:]))
            final.append(float(final_success(success[None, :])[0]))
            auc.append(area_under_curve(iterations, success))
            reached = np.flatnonzero(success >= threshold)
            self.first.append(int(iterations[reached[0]]) if reached.size else None)
            coverage = coverage_by_iteration(run)
            self.coverage.append(coverage.get(100))
            self.growth.append(growth(run, coverage))
        self.final, self.auc = np.array(final), np.array(auc)

    def cells(self) -> str:
        if not self.seeds:
            return f"| {self.name} | 0 (+{self.unfinished} unfinished) | – | – | – "
        more = f" (+{self.unfinished} unfinished)" if self.unfinished else ""
        first = ", ".join("never" if value is None else str(value) for value in self.first)
        return (
            f"| {self.name} | {len(self.seeds)}{more} | {self.final.mean():.3f} "
            f"({self.final.min():.3f}–{self.final.max():.3f}) "
            f"| {self.auc.mean():.3f} ({self.auc.min():.3f}–{self.auc.max():.3f}) | {first} "
        )


def coverage_by_iteration(run: Path) -> dict[int, float]:
    """The ``pm_coverage`` column (share of free cells with J > 0) by iteration, where the
    run has a map."""
    with (run / "metrics.csv").open() as handle:
        return {
            int(row["iteration"]): float(row["pm_coverage"])
            for row in csv.DictReader(handle)
            if row.get("pm_coverage") not in ("", None)
        }


@cache
def free_cells(cell_size: float) -> int:
    """The point G-maze's free cells at this cell size (528 at 0.25, 132 at 0.5)."""
    space = make_task("maze-point", {"cell_size": cell_size}).start_space
    return int(space.free.sum())


def growth(run: Path, coverage: dict[int, float]) -> tuple[float, float] | None:
    """Cells with J > 0 the map gained per curriculum update from GROWTH_FROM to GROWTH_TO
    (from the run's ``coverage`` by iteration), and the area (square units) they cover; None
    without a map."""
    before, after = coverage.get(GROWTH_FROM), coverage.get(GROWTH_TO)
    if before is None or after is None:
        return None
    config = json.loads((run / "config.json").read_text())
    cell_size = float(config["task_options"].get("cell_size", 0.25))
    updates = (GROWTH_TO - GROWTH_FROM) / int(config["update_every"])
    cells = (after - before) * free_cells(cell_size) / updates
    return cells, cells * cell_size**2


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threshold", type=float, default=0.75)
    args = parser.parse_args(argv)
    if not 0.0 < args.threshold <= 1.0:
        parser.error(f"--threshold must lie in (0, 1], got {args.threshold}")
    if not (STUDY / "sg-pmm").is_dir():
        print(f"error: no factor study under {STUDY}", file=sys.stderr)
        return 1
    print(
        f"| factor | SG PMM runs | seeds | final (range) | AUC to {ITERATIONS} (range) "
        f"| first ≥ {args.threshold:g} per seed | map coverage at 100 "
        f"| map growth per update, {GROWTH_FROM}–{GROWTH_TO}: cells (units²) "
        f"| RC runs | seeds | final (range) | AUC (range) | first ≥ {args.threshold:g} "
        "| AUC SG PMM − RC |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    baseline = Runs(RC_BASELINE, args.threshold)
    for factor, sg_name, rc_name in FACTORS:
        sg = Runs(sg_name, args.threshold)
        rc = baseline if rc_name in (None, RC_BASELINE) else Runs(rc_name, args.threshold)
        covered = [value for value in sg.coverage if value is not None]
        coverage = ", ".join(f"{value:.2f}" for value in covered) or "–"
        grown = [value for value in sg.growth if value is not None]
        speed = ", ".join(f"{cells:.1f} ({area:.2f})" for cells, area in grown) or "–"
        gap = bracket(sg.auc, rc.auc) if sg.seeds and rc.seeds else "–"
        if rc_name is None:
            rc_cells = f"{RC_BASELINE} (the baseline's) | | | | "
        else:
            rc_cells = rc.cells().removeprefix("| ")
        print(f"| {factor} " + sg.cells() + f"| {coverage} | {speed} | " + rc_cells + f"| {gap} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
