"""SG: the spatial gradient curriculum, paper eq. 10/11 — starts at the frontier of ability."""

from __future__ import annotations

import numpy as np

from startcurriculum.selection.base import SelectionContext, normalize


def grid_gradient_norm(
    values: np.ndarray, free: np.ndarray, half_one_sided: bool = True
) -> np.ndarray:
    """‖∇J‖ on a grid by finite differences between neighbouring cells (eq. 11).

    Along each axis, a free cell with both neighbours free uses the central difference
    ½(J[i+1] − J[i−1]); with one neighbour blocked (a wall or the grid's edge) the one-sided
    difference J[nbr] − J[i], times ½ when ``half_one_sided`` (the released code keeps the ½);
    with both blocked, 0. The score is the L2 norm over axes, 0 on walls.
    """
    values = np.where(free, values, 0.0)
    squared = np.zeros(values.shape)
    for axis in range(values.ndim):
        j_plus, ok_plus = _neighbour(values, free, axis, +1)
        j_minus, ok_minus = _neighbour(values, free, axis, -1)
        one_sided = 0.5 if half_one_sided else 1.0
        diff = np.where(
            ok_plus & ok_minus,
            0.5 * (j_plus - j_minus),
            np.where(
                ok_plus,
                one_sided * (j_plus - values),
                np.where(ok_minus, one_sided * (values - j_minus), 0.0),
            ),
        )
        squared += diff**2
    return np.where(free, np.sqrt(squared), 0.0)


def _neighbour(
    values: np.ndarray, free: np.ndarray, axis: int, step: int
) -> tuple[np.ndarray, np.ndarray]:
    """The neighbour's value and whether it is a free cell inside the grid, per cell."""
    shifted_values = np.zeros(values.shape)
    shifted_free = np.zeros(free.shape, dtype=bool)
    n = values.shape[axis]
    src = [slice(None)] * values.ndim
    dst = [slice(None)] * values.ndim
    if step > 0:
        src[axis], dst[axis] = slice(1, n), slice(0, n - 1)
    else:
        src[axis], dst[axis] = slice(0, n - 1), slice(1, n)
    shifted_values[tuple(dst)] = values[tuple(src)]
    shifted_free[tuple(dst)] = free[tuple(src)]
    return shifted_values, shifted_free


class SpatialGradient:
    """P(s₀ = s) ∝ ‖∇_s J(s)‖₂ (eq. 10), by finite differences on the map (eq. 11).

    Cells whose score is 0 get no probability; if every score is 0 the distribution is
    uniform. ``half_one_sided=False`` drops the ½ on one-sided differences at walls and edges.
    """

    name = "sg"

    def __init__(self, half_one_sided: bool = True):
        self.half_one_sided = bool(half_one_sided)

    def scores(self, context: SelectionContext) -> np.ndarray:
        return grid_gradient_norm(context.values, context.free, self.half_one_sided)

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        return normalize(self.scores(context), context.free)
