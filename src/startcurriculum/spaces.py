"""The controllable start sub-space S̄: bounds, feasibility, and a grid of cells.

A :class:`GridStartSpace` covers an axis-aligned box with equal cells; cell ``c`` along each
axis is centred at ``origin + c * cell_size``. Arrays over the grid are indexed ``[x, y, ...]``
(x grows to the right, y upwards) and flattened in C order, so the flat index of cell (x, y) in
a 2-D grid is ``x * ny + y``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from startcurriculum.errors import UserError


@dataclass(frozen=True, eq=False)
class GridStartSpace:
    """A start sub-space binned into cells, some of them walls.

    Parameters
    ----------
    free:
        Boolean mask over the grid, ``False`` on walls (infeasible cells).
    goal:
        The goal cell, one index per axis.
    cell_size:
        Edge length of a cell.
    origin:
        Coordinates of the centre of cell (0, 0, ...).
    continuous:
        ``False`` when states are the integer cell coordinates themselves (a discrete maze);
        ``True`` when a state may lie anywhere inside a cell.
    """

    free: np.ndarray
    goal: tuple[int, ...]
    cell_size: float = 1.0
    origin: tuple[float, ...] | None = None
    continuous: bool = False
    _free_flat: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        free = np.asarray(self.free, dtype=bool)
        free.setflags(write=False)
        object.__setattr__(self, "free", free)
        if self.origin is None:
            object.__setattr__(self, "origin", (0.0,) * free.ndim)
        if len(self.goal) != free.ndim or not free[tuple(self.goal)]:
            raise UserError(f"goal cell {tuple(self.goal)} is not a free cell of the grid")
        object.__setattr__(self, "_free_flat", np.flatnonzero(free))

    # -- geometry ---------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.free.ndim

    @property
    def shape(self) -> tuple[int, ...]:
        return self.free.shape

    @property
    def n_cells(self) -> int:
        return self.free.size

    @property
    def free_cells(self) -> np.ndarray:
        """Flat indices of the free cells, ascending."""
        return self._free_flat

    @property
    def low(self) -> np.ndarray:
        return np.asarray(self.origin, dtype=float) - 0.5 * self.cell_size

    @property
    def high(self) -> np.ndarray:
        return self.low + np.asarray(self.shape, dtype=float) * self.cell_size

    @property
    def goal_index(self) -> int:
        return int(np.ravel_multi_index(self.goal, self.shape))

    # -- cells <-> states -------------------------------------------------------------------
    def cell_coords(self, states: np.ndarray) -> np.ndarray:
        """Integer cell coordinates (N, d) of states (N, d); may lie outside the grid."""
        rel = (np.asarray(states, dtype=float) - np.asarray(self.origin)) / self.cell_size
        return np.floor(rel + 0.5).astype(np.int64)

    def cell_index(self, states: np.ndarray) -> np.ndarray:
        """Flat cell index of each state, -1 for states outside the grid."""
        coords = self.cell_coords(states)
        inside = np.all((coords >= 0) & (coords < np.asarray(self.shape)), axis=1)
        index = np.full(coords.shape[0], -1, dtype=np.int64)
        if inside.any():
            index[inside] = np.ravel_multi_index(tuple(coords[inside].T), self.shape)
        return index

    def cell_center(self, index: np.ndarray) -> np.ndarray:
        """Centres (N, d) of the cells with flat indices ``index``."""
        coords = np.stack(np.unravel_index(np.asarray(index, dtype=np.int64), self.shape), axis=1)
        return np.asarray(self.origin) + coords * self.cell_size

    def sample_in_cells(self, index: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One state per cell index: the centre in a discrete space, uniform inside the cell
        in a continuous one (every free cell is wholly free)."""
        centre = self.cell_center(index)
        if not self.continuous:
            return centre
        return centre + rng.uniform(-0.5, 0.5, size=centre.shape) * self.cell_size

    # -- feasibility ------------------------------------------------------------------------
    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        """True where a state lies inside the grid and in a free cell."""
        index = self.cell_index(states)
        ok = index >= 0
        ok[ok] = self.free.ravel()[index[ok]]
        return ok

    def check_start(self, state: np.ndarray) -> np.ndarray:
        """Validate one user-given start, raising a :class:`UserError` naming the problem."""
        state = np.asarray(state, dtype=float).reshape(-1)
        if state.shape[0] != self.dim:
            raise UserError(f"a start needs {self.dim} coordinates, got {state.shape[0]}")
        if not self.continuous and not np.allclose(state, np.round(state)):
            raise UserError(f"start {tuple(state)} must be integer cell coordinates")
        if not self.is_feasible(state[None])[0]:
            coords = tuple(int(c) for c in self.cell_coords(state[None])[0])
            inside = all(0 <= c < n for c, n in zip(coords, self.shape, strict=True))
            where = "inside a wall" if inside else f"outside the grid {self.shape}"
            raise UserError(f"start {tuple(state.tolist())} lies {where}")
        return state

    def sample_uniform(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n states uniform over the free space (every free cell has the same area)."""
        return self.sample_in_cells(rng.choice(self._free_flat, size=n), rng)

    def to_grid(self, flat_values: np.ndarray) -> np.ndarray:
        return np.asarray(flat_values).reshape(self.shape)
