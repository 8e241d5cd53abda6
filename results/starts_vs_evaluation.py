"""Where a PMM curriculum puts its starts, against where its policy already succeeds.

    .venv/bin/python results/starts_vs_evaluation.py RUN EVALUATION.npz [RUN EVALUATION.npz ...]

Pairs a run's map snapshot (``RUN/maps/iter_K.npz``, written by training; git ignores
``maps/``) with a ``startcurriculum evaluate`` file of the same run at the same iteration K
(its policy rolled out from every free cell). A cell is *solved* where every evaluation
episode from it succeeded, *failed* where none did, *mixed* otherwise. Prints one markdown
table: per run, those counts; the PMM's mean J on solved cells and how many of them read
J = 0 (no visit since the last refit: the PMM's value for a cell no trajectory crossed); and
the share of the curriculum's start probability on solved, failed and mixed cells, and on
cells within 2 cells (either axis) of a solved cell that reads J = 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

#: cells (Chebyshev) around a solved cell reading J = 0 within which a start counts as drawn
#: by that cell's false edge
NEAR = 2


def near(mask: np.ndarray, reach: int) -> np.ndarray:
    """Cells within ``reach`` (either axis) of a True cell of ``mask``."""
    nx, ny = mask.shape
    padded = np.pad(mask, reach)
    out = np.zeros_like(mask)
    for dx in range(2 * reach + 1):
        for dy in range(2 * reach + 1):
            out |= padded[dx : dx + nx, dy : dy + ny]
    return out


def row(run: Path, evaluation_path: Path) -> str:
    evaluation = np.load(evaluation_path)
    iteration = int(evaluation["iteration"])
    map_path = run / "maps" / f"iter_{iteration:06d}.npz"
    if not map_path.is_file():
        raise SystemExit(f"{run} has no map at iteration {iteration} ({map_path})")
    snapshot = np.load(map_path)
    free, performance = snapshot["free"], snapshot["performance"]
    if "cell_success" not in evaluation.files or evaluation["cell_success"].shape != free.shape:
        raise SystemExit(f"{evaluation_path} has no cell-by-cell success on {run}'s grid")
    success = evaluation["cell_success"]
    probability = snapshot["probabilities"] / snapshot["probabilities"][free].sum()
    solved, failed = free & (success == 1.0), free & (success == 0.0)
    mixed = free & ~solved & ~failed
    false_zero = solved & (performance == 0.0)
    drawn = near(false_zero, NEAR) & free
    return (
        f"| {run} | {iteration} | {int(solved.sum())} / {int(failed.sum())} / {int(mixed.sum())} "
        f"| {performance[solved].mean():.3f} | {int(false_zero.sum())} "
        f"| {probability[solved].sum():.3f} / {probability[failed].sum():.3f} / "
        f"{probability[mixed].sum():.3f} | {probability[drawn].sum():.3f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pairs", nargs="+", type=Path, help="RUN EVALUATION.npz, repeated")
    args = parser.parse_args()
    if len(args.pairs) % 2:
        parser.error("give pairs: a run directory, then its evaluation .npz, for every run")
    pairs = list(zip(args.pairs[::2], args.pairs[1::2], strict=True))
    for run, evaluation in pairs:
        if not (run / "maps").is_dir():
            parser.error(f"{run} has no maps/: is it a PMM run directory?")
        if evaluation.suffix != ".npz" or not evaluation.is_file():
            parser.error(f"{evaluation} is not an evaluation .npz file")
    print(
        "| run | iteration | cells solved / failed / mixed | mean J, solved | solved with J = 0 "
        f"| start probability: solved / failed / mixed | within {NEAR} of a solved J = 0 cell |"
    )
    print("|---|---|---|---|---|---|---|")
    for run, evaluation in pairs:
        print(row(run, evaluation))


if __name__ == "__main__":
    main()
