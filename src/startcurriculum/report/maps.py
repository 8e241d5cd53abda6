"""Performance map, spatial-gradient score and start distribution of one snapshot (Fig. 1b/1c)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import read_arrays
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.report.groups import new_figure
from startcurriculum.report.runs import CONFIG_FILE, method_label

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.image import AxesImage

MAPS_DIR = "maps"
_SNAPSHOT = re.compile(r"iter_(\d+)\.npz")
WALL_COLOUR = "#333333"
GOAL_COLOUR = "magenta"
# The colour maps start light (or, for J, red), so that dark-grey walls stand out everywhere.


@dataclass(frozen=True)
class CellGeometry:
    """Where a grid's cells lie in the task's own units: cell (i, j)'s centre is
    ``origin + (i, j) * size``. The mazes' cells are their units (origin 0, size 1); the point
    maze's are 0.25 wide from −0.875."""

    origin: tuple[float, float] = (0.0, 0.0)
    size: tuple[float, float] = (1.0, 1.0)

    @classmethod
    def of(cls, origin: object, size: object) -> CellGeometry:
        o = np.broadcast_to(np.asarray(origin, dtype=float), (2,))
        z = np.broadcast_to(np.asarray(size, dtype=float), (2,))
        return cls((float(o[0]), float(o[1])), (float(z[0]), float(z[1])))

    @property
    def unit_cells(self) -> bool:
        """Whether cell indices are the task's coordinates (whole-number ticks)."""
        return self.origin == (0.0, 0.0) and self.size == (1.0, 1.0)

    def extent(self, shape: tuple[int, ...]) -> tuple[float, float, float, float]:
        """``imshow``'s extent of an (nx, ny) grid: the outer edges of its cells."""
        (ox, oy), (sx, sy) = self.origin, self.size
        return (ox - sx / 2, ox + (shape[0] - 0.5) * sx, oy - sy / 2, oy + (shape[1] - 0.5) * sy)

    def place(self, cells: np.ndarray) -> np.ndarray:
        """Cell indices (..., 2) as the task's coordinates of their centres."""
        return np.asarray(self.origin) + np.asarray(cells, dtype=float) * np.asarray(self.size)


def snapshot_geometry(arrays: dict[str, np.ndarray], run_dir: Path) -> CellGeometry:
    """The snapshot's cell geometry: its own ``cell_origin`` and ``cell_size`` (written since
    2026-12-24), else :func:`run_geometry`."""
    if "cell_origin" in arrays and "cell_size" in arrays:
        return CellGeometry.of(arrays["cell_origin"], arrays["cell_size"])
    return run_geometry(run_dir, arrays["performance"].shape)


def run_geometry(run_dir: Path, shape: tuple[int, ...]) -> CellGeometry:
    """The cell geometry of the start space of the run's task, built from its config, where
    its grid has ``shape``; else cells as units (a run whose config does not build here)."""
    try:
        from startcurriculum.envs.registry import make_task

        config = json.loads((Path(run_dir) / CONFIG_FILE).read_text(encoding="utf-8"))
        task = make_task(config["task"], config.get("task_options") or {})
        cells = task.start_space.cells
        close = getattr(task, "close", None)
        if callable(close):
            close()
    except Exception:  # an old or foreign run: its config may not build here; draw cells
        return CellGeometry()
    if cells is None or cells.free.shape != tuple(shape) or len(shape) != 2:
        return CellGeometry()  # the maps draw 2-D grids only
    return CellGeometry.of(cells.origin, cells.cell_size)


def map_snapshots(run_dir: Path | str) -> dict[int, Path]:
    """The run's map snapshot files by iteration, in increasing order."""
    directory = Path(run_dir) / MAPS_DIR
    found = {}
    if directory.is_dir():
        for path in directory.iterdir():
            match = _SNAPSHOT.fullmatch(path.name)
            if match:
                found[int(match.group(1))] = path
    return dict(sorted(found.items()))


def load_snapshot(path: Path) -> dict[str, np.ndarray]:
    """The arrays of one snapshot, checked for matching (nx, ny) shapes."""
    arrays = read_arrays(
        path, "map snapshot", hint="a resumed run redraws the one at its checkpoint"
    )
    if "candidates" in arrays:
        raise UserError(
            f"{path} holds proposal states, not a map: the run's start space has no cells "
            "(its arrays: candidates, performance, probabilities)"
        )
    needed = ("performance", "score", "free", "goal")
    missing = [name for name in needed if name not in arrays]
    if missing:
        raise UserError(f"{path} lacks array(s) {', '.join(missing)}")
    shape = arrays["performance"].shape
    grids = [name for name in ("score", "probabilities", "free") if name in arrays]
    if len(shape) != 2 or any(arrays[name].shape != shape for name in grids):
        shapes = ", ".join(f"{name} {arrays[name].shape}" for name in ("performance", *grids))
        raise UserError(f"{path}: maps must share one 2-D shape, got {shapes}")
    return arrays


def plot_maps(
    run_dir: Path | str, iteration: int | None = None, out: Path | str | None = None
) -> Path:
    """Draw the performance map J, its spatial-gradient score and the start probabilities.

    ``iteration`` None takes the latest snapshot. ``out`` defaults to
    ``run_dir/maps/maps_<iteration:06d>.png``. Returns the written path.
    """
    run_dir = Path(run_dir)
    snapshots = map_snapshots(run_dir)
    if not snapshots:
        raise UserError(f"no map snapshots (maps/iter_XXXXXX.npz) in {run_dir}")
    if iteration is None:
        iteration = next(reversed(snapshots))
    elif iteration not in snapshots:
        available = ", ".join(str(k) for k in snapshots)
        raise UserError(
            f"no map snapshot for iteration {iteration} in {run_dir}; available: {available}"
        )
    arrays = load_snapshot(snapshots[iteration])
    out = run_dir / MAPS_DIR / f"maps_{iteration:06d}.png" if out is None else Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)

    wall = ~arrays["free"].astype(bool)
    panels = [
        (_performance_title(run_dir), arrays["performance"], "RdYlGn", 0.0, 1.0),
        ("SG score ‖∇J‖", arrays["score"], "YlOrRd", 0.0, None),
    ]
    if "probabilities" in arrays:
        panels.append(("start probabilities", arrays["probabilities"], "Blues", 0.0, None))

    nx, ny = wall.shape
    panel_width = 1.2 + 4.0 * nx / max(nx, ny)
    figure = new_figure(panel_width * len(panels), 0.8 + 4.0 * ny / max(nx, ny))
    goal = np.asarray(arrays["goal"]).reshape(-1)
    geometry = snapshot_geometry(arrays, run_dir)
    for index, (title, values, cmap_name, vmin, vmax) in enumerate(panels):
        axes = figure.add_subplot(1, len(panels), index + 1)
        image = masked_image(axes, values, wall, cmap_name, vmin, vmax, geometry)
        if goal.size >= 2:
            gx, gy = geometry.place(goal[:2])
            axes.plot(
                gx, gy, marker="*", markersize=12, color=GOAL_COLOUR,
                markeredgecolor="white", linestyle="none", label="goal",
            )  # fmt: skip
        if "holes" in arrays:  # holes are masked like walls; a ring tells them apart
            holes = geometry.place(np.argwhere(np.asarray(arrays["holes"], dtype=bool)))
            axes.plot(
                holes[:, 0], holes[:, 1], marker="o", markersize=8, markeredgewidth=1.5,
                fillstyle="none", color="#9ecae1", linestyle="none", label="hole",
            )  # fmt: skip
        axes.set_title(title)
        label_map_axes(axes, geometry)
        figure.colorbar(image, ax=axes, shrink=0.8)
    figure.suptitle(f"{run_title(run_dir)}, iteration {iteration}")
    figure.savefig(out, dpi=120)
    return out


def label_map_axes(axes: Axes, geometry: CellGeometry) -> None:
    """x and y in the task's units; whole-number ticks where the cells are the units."""
    from matplotlib.ticker import MaxNLocator

    axes.set_xlabel("x")
    axes.set_ylabel("y")
    if geometry.unit_cells:  # no tick between two cells
        axes.xaxis.set_major_locator(MaxNLocator(integer=True))
        axes.yaxis.set_major_locator(MaxNLocator(integer=True))


def masked_image(
    axes: Axes,
    values: np.ndarray,
    wall: np.ndarray,
    cmap_name: str,
    vmin: float,
    vmax: float | None,
    geometry: CellGeometry | None = None,
) -> AxesImage:
    """``values`` over the grid, walls in :data:`WALL_COLOUR`, placed in the task's units
    by ``geometry`` (default: cells as units)."""
    import matplotlib

    cmap = matplotlib.colormaps[cmap_name].with_extremes(bad=WALL_COLOUR)
    masked = np.ma.masked_array(np.asarray(values, dtype=float), mask=wall)
    if vmax is None:
        # A uniform or empty map still needs a non-degenerate colour scale.
        finite = masked.compressed()
        finite = finite[np.isfinite(finite)]
        top = float(finite.max()) if finite.size else 0.0
        vmax = top if top > vmin else vmin + 1.0
    # Arrays are indexed [x, y]: the transpose puts x to the right and y up.
    extent = (geometry or CellGeometry()).extent(masked.shape)
    return axes.imshow(
        masked.T,
        origin="lower",
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        interpolation="nearest",
        extent=extent,
    )


def run_title(run_dir: Path) -> str:
    """The run's method and task, as figure titles name it (the directory name when its
    config cannot be read)."""
    try:
        config = json.loads((run_dir / CONFIG_FILE).read_text(encoding="utf-8"))
        label = method_label(config)
        return f"{label} on {config['task']}" if "task" in config else label
    except (OSError, ValueError, TypeError, AttributeError):
        # The maps can be drawn without a readable config; the directory names the run.
        return run_dir.name


def _performance_title(run_dir: Path) -> str:
    """The left panel's title, naming the run's performance model when its config says."""
    try:
        performance = json.loads((run_dir / "config.json").read_text()).get("performance")
    except (OSError, ValueError, AttributeError):
        performance = None
    name = ""
    if isinstance(performance, str) and performance in PERFORMANCE_MODELS:
        name = PERFORMANCE_MODELS.get(performance).title
    return f"performance J ({name})" if name else "performance J"
