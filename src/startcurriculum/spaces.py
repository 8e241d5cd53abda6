"""The controllable start sub-space S̄: what a start is, which starts are feasible, and cells.

Three kinds implement the :class:`StartSpace` protocol:

- :class:`GridStartSpace`: an axis-aligned box of any dimension cut into cells (per-axis
  origin and cell size), some of them walls. The mazes are 2-D cases: a discrete maze's states
  are the cell coordinates themselves, a continuous maze's states lie anywhere in a free cell.
- :class:`BoxStartSpace`: a box with a feasibility function (a ball at least some distance from
  every block), binned per axis so that map models have cells; a cell is free when its centre
  is feasible, and starts are drawn by rejection against the function itself.
- :class:`FiniteStartSet`: an n × d array of feasible states (an arm's configurations found by
  random walks from the goal); uniform sampling and proposals draw rows. It has no cells: map
  models refuse it and name a network model instead.

Every kind says how to sample uniformly, what is feasible, its initial starts (supplied by the
task: a goal region, states near the goal) and its evaluation starts (a fixed set,
reproducible from a generator). Arrays over a grid are indexed ``[x, y, ...]`` (x grows to the
right, y upwards) and flattened in C order, so the flat index of cell (x, y) in a 2-D grid is
``x * ny + y``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from startcurriculum.errors import UserError
from startcurriculum.selection.probes import ProbeCache, ProbeStore

#: candidates drawn per cell and round when a box samples inside partly feasible cells
_CANDIDATES = 8
#: the largest grid a map PM model may keep (dense arrays of this many cells, several of them)
MAP_CELL_LIMIT = 10**7


@runtime_checkable
class StartSpace(Protocol):
    """What the curriculum, the PM models and the baselines need from a start space.

    ``low``/``high`` bound the space (trajectory states may lie anywhere inside them; a start
    must also be feasible). ``cells`` is the grid a map model bins into, or ``None``.
    """

    @property
    def dim(self) -> int: ...

    @property
    def low(self) -> np.ndarray: ...

    @property
    def high(self) -> np.ndarray: ...

    @property
    def continuous(self) -> bool:
        """True when a state may be any real point (not only integer cell coordinates)."""
        ...

    @property
    def cells(self) -> GridStartSpace | None: ...

    @property
    def goal_state(self) -> np.ndarray:
        """s̄ of the goal (a point: SAGG-RIAC measures competence as distance to it)."""
        ...

    def sample_uniform(self, n: int, rng: np.random.Generator) -> np.ndarray: ...

    def sample_initial(self, n: int, rng: np.random.Generator) -> np.ndarray: ...

    def evaluation_starts(self, per_start: int, rng: np.random.Generator) -> np.ndarray: ...

    def is_feasible(self, states: np.ndarray) -> np.ndarray: ...

    def contains(self, states: np.ndarray) -> np.ndarray: ...

    def check_start(self, state: np.ndarray) -> np.ndarray: ...


def require_cells(space: StartSpace, model: str) -> GridStartSpace:
    """The grid of ``space`` for a map model, or a one-line :class:`UserError` naming a network
    model instead (no grid, or one larger than :data:`MAP_CELL_LIMIT` cells)."""
    grid = space.cells
    if grid is None:
        raise UserError(
            f"{model} needs a start space with cells; {type(space).__name__} has none: "
            "use a network PM model (--performance pmn)"
        )
    if grid.n_cells > MAP_CELL_LIMIT:
        raise UserError(
            f"{model} over {grid.n_cells:.3g} cells exceeds the map limit of "
            f"{MAP_CELL_LIMIT:.0e} cells: use a network PM model (--performance pmn)"
        )
    return grid


def input_bounds(space: StartSpace) -> tuple[np.ndarray, np.ndarray]:
    """Finite per-axis bounds to scale network inputs by: the space's own, or for an
    unbounded axis of a finite set the extent of its states."""
    low, high = np.asarray(space.low, dtype=float), np.asarray(space.high, dtype=float)
    if np.isfinite(low).all() and np.isfinite(high).all():
        return low, high
    states = getattr(space, "states", None)
    if states is None:
        raise ValueError(f"{type(space).__name__} has unbounded axes and no states to scale by")
    lo, hi = states.min(axis=0), states.max(axis=0)
    hi = np.where(hi > lo, hi, lo + 1.0)
    return np.where(np.isfinite(low), low, lo), np.where(np.isfinite(high), high, hi)


def _as_float_rows(states: np.ndarray, dim: int) -> np.ndarray:
    return np.asarray(states, dtype=float).reshape(-1, dim)


def _within(states: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return np.all((states >= low) & (states <= high), axis=1) & np.isfinite(states).all(axis=1)


def _check_dims(state: np.ndarray, dim: int) -> np.ndarray:
    state = np.asarray(state, dtype=float).reshape(-1)
    if state.shape[0] != dim:
        raise UserError(f"a start needs {dim} coordinates, got {state.shape[0]}")
    if not np.isfinite(state).all():
        raise UserError(f"start {tuple(state.tolist())} is not finite")
    return state


@dataclass(frozen=True, eq=False)
class GridStartSpace:
    """A start sub-space binned into cells, some of them walls.

    Parameters
    ----------
    free:
        Boolean mask over the grid, ``False`` on walls (infeasible cells); any dimension.
    goal:
        The goal cell, one index per axis. When ``initial_cells`` is not given the initial
        starts lie in it (the mazes: the first iterations start at the goal).
    cell_size:
        Edge length of a cell: one number, or one per axis.
    origin:
        Coordinates of the centre of cell (0, 0, ...).
    continuous:
        ``False`` when states are the integer cell coordinates themselves (a discrete maze);
        ``True`` when a state may lie anywhere inside a cell.
    initial_cells:
        Cells (k, dim) the initial starts are drawn from, uniformly (default: the goal cell).
    """

    free: np.ndarray
    goal: tuple[int, ...]
    cell_size: float | tuple[float, ...] = 1.0
    origin: tuple[float, ...] | None = None
    continuous: bool = False
    initial_cells: np.ndarray | None = None
    _size: np.ndarray = field(init=False, repr=False)
    _initial_flat: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        free = np.asarray(self.free, dtype=bool)
        free.setflags(write=False)
        object.__setattr__(self, "free", free)
        origin = (0.0,) * free.ndim if self.origin is None else self.origin
        object.__setattr__(self, "origin", origin)
        size = np.broadcast_to(np.asarray(self.cell_size, dtype=float), (free.ndim,)).copy()
        if len(origin) != free.ndim or not np.all(size > 0):
            raise UserError(
                f"a {free.ndim}-D grid needs {free.ndim} origin coordinates and positive cell "
                f"sizes, got origin {self.origin} and cell size {self.cell_size}"
            )
        object.__setattr__(self, "_size", size)
        goal = tuple(int(g) for g in self.goal)
        inside = len(goal) == free.ndim and all(
            0 <= g < n for g, n in zip(goal, free.shape, strict=True)
        )
        if not inside or not free[goal]:
            raise UserError(f"goal cell {goal} is not a free cell of the grid {free.shape}")
        object.__setattr__(self, "goal", goal)
        cells = np.asarray([goal] if self.initial_cells is None else self.initial_cells)
        cells = cells.astype(np.int64).reshape(-1, free.ndim)
        flat = self.cell_index(self.cell_center_of_coords(cells))
        if cells.shape[0] == 0 or np.any(flat < 0) or not free.ravel()[flat].all():
            raise UserError("initial cells must be free cells of the grid")
        object.__setattr__(self, "_initial_flat", flat)

    @classmethod
    def from_bounds(
        cls,
        low: Sequence[float],
        high: Sequence[float],
        cells: Sequence[int],
        free: np.ndarray | None = None,
        goal: Sequence[int] | None = None,
        initial_cells: np.ndarray | None = None,
        continuous: bool = True,
    ) -> GridStartSpace:
        """A grid over the box [low, high] with ``cells[i]`` cells along axis i (all free by
        default; goal: the middle cell)."""
        low_a, high_a = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        shape = tuple(int(c) for c in cells)
        if not (low_a.shape == high_a.shape == (len(shape),)) or not np.all(high_a > low_a):
            raise UserError(f"a grid needs low < high per axis, got {low} and {high}")
        size = (high_a - low_a) / np.asarray(shape)
        free_mask = np.ones(shape, dtype=bool) if free is None else free
        goal_cell = tuple(s // 2 for s in shape) if goal is None else tuple(goal)
        return cls(
            free=free_mask,
            goal=goal_cell,
            cell_size=tuple(size.tolist()),
            origin=tuple((low_a + 0.5 * size).tolist()),
            continuous=continuous,
            initial_cells=initial_cells,
        )

    # -- geometry ---------------------------------------------------------------------------
    @property
    def cells(self) -> GridStartSpace:
        return self

    @property
    def dim(self) -> int:
        return self.free.ndim

    @property
    def shape(self) -> tuple[int, ...]:
        return self.free.shape

    @property
    def n_cells(self) -> int:
        return self.free.size

    @cached_property
    def free_cells(self) -> np.ndarray:
        """Flat indices of the free cells, ascending (computed on first use)."""
        return np.flatnonzero(self.free)

    @property
    def sizes(self) -> np.ndarray:
        """Cell edge length per axis."""
        return self._size

    @property
    def low(self) -> np.ndarray:
        return np.asarray(self.origin, dtype=float) - 0.5 * self._size

    @property
    def high(self) -> np.ndarray:
        return self.low + np.asarray(self.shape, dtype=float) * self._size

    @property
    def goal_index(self) -> int:
        return int(np.ravel_multi_index(self.goal, self.shape))

    @property
    def goal_state(self) -> np.ndarray:
        return self.cell_center(np.array([self.goal_index]))[0].astype(float)

    @property
    def initial_index(self) -> np.ndarray:
        """Flat indices of the initial cells."""
        return self._initial_flat

    def initial_probabilities(self) -> np.ndarray:
        """The initial start distribution over the grid: uniform over the initial cells."""
        p = np.zeros(self.n_cells)
        np.add.at(p, self._initial_flat, 1.0 / self._initial_flat.shape[0])
        return p.reshape(self.shape)

    # -- cells <-> states -------------------------------------------------------------------
    def cell_coords(self, states: np.ndarray) -> np.ndarray:
        """Integer cell coordinates (N, d) of states (N, d); may lie outside the grid."""
        rel = (np.asarray(states, dtype=float) - np.asarray(self.origin)) / self._size
        return np.floor(rel + 0.5).astype(np.int64)

    def cell_index(self, states: np.ndarray) -> np.ndarray:
        """Flat cell index of each state, -1 for states outside the grid."""
        coords = self.cell_coords(states)
        inside = np.all((coords >= 0) & (coords < np.asarray(self.shape)), axis=1)
        index = np.full(coords.shape[0], -1, dtype=np.int64)
        if inside.any():
            index[inside] = np.ravel_multi_index(tuple(coords[inside].T), self.shape)
        return index

    def cell_center_of_coords(self, coords: np.ndarray) -> np.ndarray:
        return np.asarray(self.origin) + np.asarray(coords) * self._size

    def cell_center(self, index: np.ndarray) -> np.ndarray:
        """Centres (N, d) of the cells with flat indices ``index``."""
        coords = np.stack(np.unravel_index(np.asarray(index, dtype=np.int64), self.shape), axis=1)
        return self.cell_center_of_coords(coords)

    def sample_in_cells(self, index: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One state per cell index: the centre in a discrete space, uniform inside the cell
        in a continuous one (every free cell is wholly free)."""
        centre = self.cell_center(index)
        if not self.continuous:
            return centre
        return centre + rng.uniform(-0.5, 0.5, size=centre.shape) * self._size

    def to_grid(self, flat_values: np.ndarray) -> np.ndarray:
        return np.asarray(flat_values).reshape(self.shape)

    # -- feasibility ------------------------------------------------------------------------
    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        """True where a state lies inside the grid and in a free cell."""
        index = self.cell_index(states)
        ok = index >= 0
        ok[ok] = self.free.ravel()[index[ok]]
        return ok

    def contains(self, states: np.ndarray) -> np.ndarray:
        """True where a state lies inside the grid's box (walls included)."""
        return _within(_as_float_rows(states, self.dim), self.low, self.high)

    def check_start(self, state: np.ndarray) -> np.ndarray:
        """Validate one user-given start, raising a :class:`UserError` naming the problem."""
        state = _check_dims(state, self.dim)
        if not self.continuous and not np.allclose(state, np.round(state)):
            raise UserError(f"start {tuple(state)} must be integer cell coordinates")
        if not self.is_feasible(state[None])[0]:
            coords = tuple(int(c) for c in self.cell_coords(state[None])[0])
            inside = all(0 <= c < n for c, n in zip(coords, self.shape, strict=True))
            where = "inside a wall" if inside else f"outside the grid {self.shape}"
            raise UserError(f"start {tuple(state.tolist())} lies {where}")
        return state

    # -- starts -----------------------------------------------------------------------------
    def sample_uniform(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n states uniform over the free space (every free cell has the same area)."""
        return self.sample_in_cells(rng.choice(self.free_cells, size=n), rng)

    def sample_initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n initial starts: in the goal cell, or uniform over the initial cells."""
        cells = self._initial_flat
        picks = np.full(n, cells[0]) if cells.shape[0] == 1 else rng.choice(cells, size=n)
        return self.sample_in_cells(picks, rng)

    def evaluation_starts(self, per_start: int, rng: np.random.Generator) -> np.ndarray:
        """Every free cell ``per_start`` times (uniform inside the cell if continuous)."""
        return self.sample_in_cells(np.repeat(self.free_cells, per_start), rng)


class BoxStartSpace(GridStartSpace):
    """A box [low, high] with a feasibility function, binned per axis for map models.

    ``feasible(states (N, d)) -> (N,) bool`` decides what a start is; a cell of the binning is
    free when its centre is feasible. Uniform starts are exact (rejection over the box), and a
    start drawn in a cell is uniform over the feasible part of the cell (rejection, the centre
    after ``tries`` misses).
    """

    #: ``(N, d) -> (N,) bool``: which states are feasible starts
    feasible: Callable[[np.ndarray], np.ndarray]
    #: candidates per cell before a start drawn in it falls back to the centre
    tries: int
    _goal_point: np.ndarray

    def __init__(
        self,
        low: ArrayLike,
        high: ArrayLike,
        feasible: Callable[[np.ndarray], np.ndarray],
        cell_size: float | Sequence[float],
        goal: ArrayLike,
        initial_cells: np.ndarray | None = None,
        tries: int = 64,
    ):
        low_a, high_a = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        size = np.broadcast_to(np.asarray(cell_size, dtype=float), low_a.shape)
        shape = np.round((high_a - low_a) / size).astype(np.int64)
        if not np.allclose(shape * size, high_a - low_a) or np.any(shape <= 0):
            raise UserError(f"cell size {cell_size!s} does not divide the box {low!s} .. {high!s}")
        cells = float(np.prod(shape.astype(float)))
        if cells > MAP_CELL_LIMIT:
            raise UserError(
                f"binning the box into cells of {cell_size} gives {cells:.3g} cells, over the "
                f"limit of {MAP_CELL_LIMIT:.0e}: use a coarser cell size, or a FiniteStartSet "
                "with a network PM model"
            )
        origin = low_a + 0.5 * size
        centres = np.stack(
            np.meshgrid(
                *[origin[i] + size[i] * np.arange(shape[i]) for i in range(len(shape))],
                indexing="ij",
            ),
            axis=-1,
        ).reshape(-1, len(shape))
        free = np.asarray(feasible(centres), dtype=bool).reshape(tuple(shape))
        goal_cell = tuple(np.floor((np.asarray(goal, float) - low_a) / size).astype(int))
        object.__setattr__(self, "feasible", feasible)
        object.__setattr__(self, "tries", int(tries))
        object.__setattr__(self, "_goal_point", np.asarray(goal, dtype=float))
        super().__init__(
            free=free,
            goal=goal_cell,
            cell_size=tuple(size.tolist()),
            origin=tuple(origin.tolist()),
            continuous=True,
            initial_cells=initial_cells,
        )

    @property
    def goal_state(self) -> np.ndarray:
        return self._goal_point.copy()

    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        states = _as_float_rows(states, self.dim)
        ok = self.contains(states)
        if ok.any():
            ok[ok] = np.asarray(self.feasible(states[ok]), dtype=np.bool_)
        return ok

    def check_start(self, state: np.ndarray) -> np.ndarray:
        state = _check_dims(state, self.dim)
        if not self.contains(state[None])[0]:
            raise UserError(
                f"start {tuple(state.tolist())} lies outside the box "
                f"{tuple(self.low.tolist())} .. {tuple(self.high.tolist())}"
            )
        if not self.is_feasible(state[None])[0]:
            raise UserError(f"start {tuple(state.tolist())} is infeasible (inside an obstacle)")
        return state

    def sample_in_cells(self, index: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        centre = self.cell_center(index)
        out = centre.copy()
        todo = np.arange(centre.shape[0])
        # Candidates in batches of 8 per cell: one feasibility call covers most cells at once.
        for _ in range(-(-self.tries // _CANDIDATES)):
            if todo.shape[0] == 0:
                break
            offsets = rng.uniform(-0.5, 0.5, size=(todo.shape[0], _CANDIDATES, self.dim))
            draws = centre[todo, None, :] + offsets * self._size
            ok = self.is_feasible(draws.reshape(-1, self.dim)).reshape(todo.shape[0], -1)
            found = ok.any(axis=1)
            first = ok.argmax(axis=1)
            out[todo[found]] = draws[found, first[found]]
            todo = todo[~found]
        return out

    def sample_uniform(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n states exactly uniform over the feasible part of the box (rejection)."""
        found: list[np.ndarray] = []
        missing = n
        while missing > 0:
            draws = rng.uniform(self.low, self.high, size=(max(2 * missing, 16), self.dim))
            draws = draws[self.is_feasible(draws)][:missing]
            found.append(draws)
            missing -= draws.shape[0]
        return np.concatenate(found) if found else np.zeros((0, self.dim))


@dataclass(frozen=True, eq=False, init=False)
class FiniteStartSet:
    """A finite set of feasible starts: an (n, d) array, sampled uniformly by row.

    Parameters
    ----------
    states:
        The feasible starts (n, d).
    initial:
        Indices into ``states`` of the initial starts (states near the goal), drawn uniformly.
    goal:
        s̄ of the goal (default: the first initial state).
    low, high:
        Bounds of the space that trajectory states live in (default: unbounded), e.g. joint
        ranges; a user-given start must lie inside them.
    feasible:
        Optional ``(N, d) -> (N,) bool`` constraint for states that are not rows of the set
        (SG's probes s ± Δeᵢ); default: inside the bounds.
    evaluation_size:
        Size of the fixed evaluation subset, drawn without replacement.
    probe_store:
        Optional :class:`~startcurriculum.selection.probes.ProbeStore` for the feasibility
        of the rows' SG probes. Without one the verdicts are kept in memory, row by row as
        candidates are probed; with one the whole table for a Δ is loaded on first use, or
        computed and saved.

    Notes
    -----
    A row's probes s ± Δeᵢ are fixed, so :meth:`probe_feasibility` checks each row's only
    once per Δ: an SG update over proposals drawn from the set then costs a table lookup
    instead of 2d constraint checks per proposal (the key insertion's contact check is most
    of its update). The verdicts are the constraint's own, bit for bit.
    """

    # The fields as the constructor leaves them: ``goal``, ``low`` and ``high`` are always
    # arrays (the constructor fills in the defaults), so the set meets :class:`StartSpace`.
    states: np.ndarray
    initial: np.ndarray
    goal: np.ndarray
    low: np.ndarray
    high: np.ndarray
    feasible: Callable[[np.ndarray], np.ndarray] | None
    evaluation_size: int
    continuous: bool
    probe_store: ProbeStore | None
    #: SG's probes' feasibility per row (:class:`~startcurriculum.selection.probes.ProbeCache`)
    _probes: ProbeCache = field(repr=False)

    def __init__(
        self,
        states: np.ndarray,
        initial: np.ndarray,
        goal: np.ndarray | None = None,
        low: np.ndarray | None = None,
        high: np.ndarray | None = None,
        feasible: Callable[[np.ndarray], np.ndarray] | None = None,
        evaluation_size: int = 100,
        continuous: bool = True,
        probe_store: ProbeStore | None = None,
    ):
        object.__setattr__(self, "feasible", feasible)
        object.__setattr__(self, "evaluation_size", evaluation_size)
        object.__setattr__(self, "continuous", continuous)
        object.__setattr__(self, "probe_store", probe_store)
        states = np.asarray(states, dtype=float)
        if states.ndim != 2 or states.shape[0] == 0 or not np.isfinite(states).all():
            raise UserError(f"a finite start set needs a finite (n, d) array, got {states.shape}")
        states.setflags(write=False)
        object.__setattr__(self, "states", states)
        initial = np.asarray(initial, dtype=np.int64).reshape(-1)
        if initial.shape[0] == 0 or initial.min() < 0 or initial.max() >= states.shape[0]:
            raise UserError(f"initial starts must be indices into the {states.shape[0]} states")
        object.__setattr__(self, "initial", initial)
        d = states.shape[1]
        low = np.full(d, -np.inf) if low is None else np.asarray(low, dtype=float)
        high = np.full(d, np.inf) if high is None else np.asarray(high, dtype=float)
        if low.shape != (d,) or high.shape != (d,) or not np.all(low < high):
            raise UserError(f"bounds of a {d}-D start set need low < high per axis")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        if not _within(states, low, high).all():
            raise UserError("every state of a finite start set must lie inside its bounds")
        goal = states[initial[0]] if goal is None else np.asarray(goal, dtype=float)
        object.__setattr__(self, "goal", goal)
        if not self.evaluation_size > 0:
            raise UserError(f"evaluation_size must be positive, got {self.evaluation_size}")
        object.__setattr__(self, "_probes", ProbeCache(states, self.is_feasible, probe_store))

    @property
    def dim(self) -> int:
        return int(self.states.shape[1])

    @property
    def size(self) -> int:
        return int(self.states.shape[0])

    @property
    def cells(self) -> None:
        return None

    @property
    def goal_state(self) -> np.ndarray:
        return np.array(self.goal, dtype=float)

    def contains(self, states: np.ndarray) -> np.ndarray:
        return _within(_as_float_rows(states, self.dim), self.low, self.high)

    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        states = _as_float_rows(states, self.dim)
        ok = self.contains(states)
        if self.feasible is not None and ok.any():
            ok[ok] = np.asarray(self.feasible(states[ok]), dtype=bool)
        return ok

    def check_start(self, state: np.ndarray) -> np.ndarray:
        state = _check_dims(state, self.dim)
        if not self.is_feasible(state[None])[0]:
            raise UserError(f"start {tuple(state.tolist())} is not a feasible start of the set")
        return state

    def probe_feasibility(self, candidates: np.ndarray, delta: float) -> np.ndarray:
        """(n · 2d,) :meth:`is_feasible` of the probes
        :func:`~startcurriculum.selection.probes.probe_states` of candidates (n, d).
        Candidates that are rows of the set are answered from the rows' table for this Δ
        (checked on first sight), others are checked each time."""
        return self._probes.feasibility(_as_float_rows(candidates, self.dim), delta)

    def probe_table(self, delta: float) -> np.ndarray:
        """(n, 2d) the feasibility of every row's probes at Δ, computed where not yet known."""
        return self._probes.table(delta)

    def sample_uniform(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.states[rng.integers(self.size, size=n)].copy()

    def sample_initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.states[self.initial[rng.integers(self.initial.shape[0], size=n)]].copy()

    def evaluation_starts(self, per_start: int, rng: np.random.Generator) -> np.ndarray:
        """A fixed subset of ``evaluation_size`` states (from ``rng``), each ``per_start``
        times."""
        size = min(self.evaluation_size, self.size)
        picks = np.sort(rng.choice(self.size, size=size, replace=False))
        return np.repeat(self.states[picks], per_start, axis=0)


def grid_distances(free: np.ndarray, goal: tuple[int, ...]) -> np.ndarray:
    """Fewest moves between face-adjacent free cells from ``goal`` to every cell of an n-D
    grid; -1 on walls and on free cells no path reaches."""
    free = np.asarray(free, dtype=bool)
    distance = np.full(free.shape, -1, dtype=np.int64)
    frontier = np.zeros(free.shape, dtype=bool)
    frontier[tuple(goal)] = True
    step = 0
    while frontier.any():
        distance[frontier] = step
        grown = np.zeros_like(frontier)
        for axis in range(free.ndim):
            ahead = [slice(None)] * free.ndim
            behind = [slice(None)] * free.ndim
            ahead[axis], behind[axis] = slice(1, None), slice(None, -1)
            grown[tuple(ahead)] |= frontier[tuple(behind)]
            grown[tuple(behind)] |= frontier[tuple(ahead)]
        frontier = grown & free & (distance < 0)
        step += 1
    return distance
