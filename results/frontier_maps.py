"""Where a curriculum's frontier stands, from the maps a run saves every 100 iterations,
and where a policy succeeds, from ``startcurriculum evaluate``'s cell-by-cell files.

    .venv/bin/python results/frontier_maps.py results/fig6a-1500/sg-pmm/seed_0 ... [--split 94]
    .venv/bin/python results/frontier_maps.py docs/results/fig6a-1500/evaluation/*/*.npz

Reads each run's ``maps/iter_*.npz`` (written by training; git ignores ``maps/``, so only
on the machine that trained it) and prints a markdown table: per saved iteration, the cells
the run's PMM covers (J > 0; a baseline's is the PMM kept beside it) on the goal's side of a
path distance ``--split`` (in cells, along free face-adjacent cells from the goal's cell) and
beyond it, the mean J beyond it, and the share
of the curriculum's start distribution that lies beyond it; then how many cells the
distribution puts weight on, how flat it is there (its largest over its smallest
probability) and its share on cells whose J is below 0.1.
On the point G-maze the bottom-right corner lies 94–96 cells from the goal, so the default
split says whether the frontier has passed it. For an evaluation file (``.npz``) it prints
the success of the episodes from each side of the split, and over all of them. Given more than
once (``--split 35 --split 50``), ``--split`` cuts an evaluation into distance bands (≤ 35,
36–50, beyond 50) and prints a map table for each split.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from startcurriculum.experiments.evaluate import grid_distances


def rows(run: Path, split: int) -> list[str]:
    out = []
    for path in sorted((run / "maps").glob("iter_*.npz")):
        snapshot = np.load(path)
        free, performance = snapshot["free"], snapshot["performance"]
        probabilities = snapshot["probabilities"]
        distance = grid_distances(free, tuple(int(g) for g in snapshot["goal"]))
        near = free & (distance >= 0) & (distance <= split)
        far = free & (distance > split)
        covered = performance > 0
        support = free & (probabilities > 0)
        spread = probabilities[support].max() / probabilities[support].min()
        total = probabilities[free].sum()
        out.append(
            f"| {run} | {int(snapshot['iteration'])} "
            f"| {int((covered & near).sum())} / {int(near.sum())} "
            f"| {int((covered & far).sum())} / {int(far.sum())} "
            f"| {performance[far].mean():.3f} "
            f"| {probabilities[far].sum() / total:.3f} "
            f"| {int(support.sum())} | {spread:.2f} "
            f"| {probabilities[support & (performance < 0.1)].sum() / total:.3f} |"
        )
    return out


def bands(splits: list[int]) -> list[tuple[int, float, str]]:
    """The distance bands (low, high] that sorted ``splits`` cut, each with its name."""
    edges = [-1, *splits]
    out: list[tuple[int, float, str]] = []
    for low, high in zip(edges, splits, strict=False):
        if low < 0:
            name = f"path ≤ {high}"
        else:
            name = f"path {high}" if high == low + 1 else f"path {low + 1}–{high}"
        out.append((low, high, name))
    return [*out, (splits[-1], np.inf, f"beyond {splits[-1]}")]


def evaluation_row(path: Path, cuts: list[tuple[int, float, str]]) -> str:
    evaluation = np.load(path)
    if str(evaluation["distance_unit"]) != "cells":
        raise SystemExit(f"{path}: its distances are not path distances in cells")
    success, distance = evaluation["success"], evaluation["distance"]
    cells = [f"| {path} | {int(evaluation['iteration'])} | {success.mean():.3f} "]
    for low, high, _ in cuts:
        band = (distance > low) & (distance <= high)
        share = f"{success[band].mean():.3f}" if band.any() else "–"
        cells.append(f"| {share} ({int(band.sum())}) ")
    return "".join(cells) + "|"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "runs", nargs="+", type=Path, help="run directories with maps/, or evaluation .npz files"
    )
    parser.add_argument(
        "--split",
        type=int,
        action="append",
        help="path distance in cells (default 94); give it again for distance bands",
    )
    args = parser.parse_args()
    splits = sorted(set(args.split or [94]))
    if splits[0] < 0:
        parser.error(f"--split must be a distance of 0 cells or more, got {splits[0]}")
    evaluations = [path for path in args.runs if path.suffix == ".npz"]
    runs = [path for path in args.runs if path.suffix != ".npz"]
    for path in evaluations:
        if not path.is_file():
            parser.error(f"{path} does not exist")
    for run in runs:
        if not sorted((run / "maps").glob("iter_*.npz")):
            parser.error(f"{run} has no maps/iter_*.npz: is it a run directory?")
    if evaluations:
        cuts = bands(splits)
        names = [name for _, _, name in cuts]
        print(
            "| evaluation | iteration | success, all | "
            + " | ".join(f"{name} (episodes)" for name in names)
            + " |"
        )
        print("|---|---|---|" + "---|" * len(names))
        print("\n".join(evaluation_row(path, cuts) for path in evaluations))
    for index, split in enumerate(splits if runs else []):
        if evaluations or index:
            print()
        print(
            f"| run | iteration | covered, path ≤ {split} | covered, beyond "
            "| mean J beyond | start probability beyond | start cells (p > 0) "
            "| largest / smallest p | start probability on J < 0.1 |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for run in runs:
            print("\n".join(rows(run, split)))


if __name__ == "__main__":
    main()
