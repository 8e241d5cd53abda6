"""Performance map, spatial-gradient score and start distribution of one snapshot (Fig. 1b/1c)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.errors import UserError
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
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: np.asarray(data[name]) for name in data.files}
    except OSError as exc:
        raise UserError(f"cannot read map snapshot {path}: {exc.strerror or exc}") from None
    except Exception as exc:  # zipfile, zlib and numpy each raise their own kinds
        raise UserError(
            f"map snapshot {path} is damaged ({type(exc).__name__}: {exc}); "
            "a resumed run redraws the one at its checkpoint"
        ) from None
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

    from matplotlib.ticker import MaxNLocator

    nx, ny = wall.shape
    panel_width = 1.2 + 4.0 * nx / max(nx, ny)
    figure = new_figure(panel_width * len(panels), 0.8 + 4.0 * ny / max(nx, ny))
    goal = np.asarray(arrays["goal"]).reshape(-1)
    for index, (title, values, cmap_name, vmin, vmax) in enumerate(panels):
        axes = figure.add_subplot(1, len(panels), index + 1)
        image = masked_image(axes, values, wall, cmap_name, vmin, vmax)
        if goal.size >= 2:
            axes.plot(
                goal[0], goal[1], marker="*", markersize=12, color=GOAL_COLOUR,
                markeredgecolor="white", linestyle="none", label="goal",
            )  # fmt: skip
        if "holes" in arrays:  # holes are masked like walls; a ring tells them apart
            hx, hy = np.nonzero(np.asarray(arrays["holes"], dtype=bool))
            axes.plot(
                hx, hy, marker="o", markersize=8, markeredgewidth=1.5, fillstyle="none",
                color="#9ecae1",
                linestyle="none", label="hole",
            )  # fmt: skip
        axes.set_title(title)
        axes.set_xlabel("x")
        axes.set_ylabel("y")
        axes.xaxis.set_major_locator(MaxNLocator(integer=True))
        axes.yaxis.set_major_locator(MaxNLocator(integer=True))
        figure.colorbar(image, ax=axes, shrink=0.8)
    figure.suptitle(f"{run_title(run_dir)}, iteration {iteration}")
    figure.savefig(out, dpi=120)
    return out


def masked_image(
    axes: Axes,
    values: np.ndarray,
    wall: np.ndarray,
    cmap_name: str,
    vmin: float,
    vmax: float | None,
) -> AxesImage:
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
    return axes.imshow(
        masked.T, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax, interpolation="nearest"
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
