"""Drawing a per-start evaluation (:mod:`startcurriculum.experiments.evaluate`): success in
each cell of the maze, and success against distance from the goal."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.experiments.rundir import atomic_write
from startcurriculum.report.groups import new_figure
from startcurriculum.report.maps import GOAL_COLOUR, CellGeometry, label_map_axes, masked_image

if TYPE_CHECKING:
    from startcurriculum.experiments.evaluate import StartEvaluation


def plot_evaluation(evaluation: StartEvaluation, out: Path | str, title: str) -> Path:
    """One PNG: the success rate of every cell (2-D grids only) beside success by distance;
    written whole or not at all."""
    out = Path(out)
    grid = evaluation.cell_success
    has_map = grid is not None and grid.ndim == 2
    figure = new_figure(10.0 if has_map else 5.0, 4.2)
    if has_map and grid is not None:
        axes = figure.add_subplot(1, 2, 1)
        wall = ~np.asarray(evaluation.free, dtype=bool)
        geometry = CellGeometry()
        if evaluation.cell_origin is not None and evaluation.cell_size is not None:
            geometry = CellGeometry.of(evaluation.cell_origin, evaluation.cell_size)
        image = masked_image(axes, grid, wall, "RdYlGn", 0.0, 1.0, geometry)
        gx, gy = geometry.place(np.asarray(evaluation.goal).reshape(-1)[:2])
        axes.plot(
            gx, gy, marker="*", markersize=12, color=GOAL_COLOUR,
            markeredgecolor="white", linestyle="none",
        )  # fmt: skip
        axes.set_title("success rate from each cell")
        label_map_axes(axes, geometry)
        figure.colorbar(image, ax=axes, shrink=0.8)
    axes = figure.add_subplot(1, 2, 2) if has_map else figure.add_subplot(1, 1, 1)
    bands = evaluation.by_distance()
    if bands:
        middles = [(low + high) / 2 for low, high, _, _ in bands]
        rates = [rate for *_, rate in bands]
        # a band of one distance (low == high) is drawn one unit wide
        widths = [high - low if high > low else 1.0 for low, high, _, _ in bands]
        axes.bar(middles, rates, width=widths, align="center", color="#4c72b0", edgecolor="white")
    unit = "cells, shortest free path" if evaluation.distance_unit == "cells" else "straight line"
    axes.set_xlabel(f"distance from the goal ({unit})")
    axes.set_ylabel("success rate")
    axes.set_ylim(0.0, 1.0)
    axes.set_title("success by distance from the goal\n(bands of equal episode counts)")
    # One evaluation from every start, not the reports' final success (the mean of the last
    # three training evaluations): the title says which it is.
    figure.suptitle(
        f"{title}, iteration {evaluation.iteration}\nsuccess from every evaluation start "
        f"{evaluation.success_rate:.3f} ({evaluation.success.size} episodes)"
    )
    atomic_write(out, lambda handle: figure.savefig(handle, format="png", dpi=120))
    return out
