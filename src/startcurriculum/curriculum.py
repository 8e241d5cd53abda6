"""Algorithm 1 of the paper: the bookkeeping that turns a PM model and a selector into starts."""

from __future__ import annotations

from typing import Any

import numpy as np

from startcurriculum.episodes import StartDistribution, TrajectoryBatch
from startcurriculum.performance.base import MapPerformance, PerformanceModel, Snapshots
from startcurriculum.selection.base import SelectionContext, Selector
from startcurriculum.spaces import GridStartSpace, StartSpace

#: ``uniform_share=ADAPTIVE``: ε follows the PM model's estimate of the success from uniform
#: starts (:class:`StartCurriculum`)
ADAPTIVE = "adaptive"
#: ``initial_starts``: before the first update, the space's initial starts (the task's: the
#: goal cell of a maze; the paper's) or uniform starts over the feasible starts
INITIAL_STARTS = ("space", "uniform")


def check_initial_starts(value: object) -> str:
    """``value`` as an ``initial_starts`` choice (:data:`INITIAL_STARTS`); else ValueError."""
    if value not in INITIAL_STARTS:
        raise ValueError(
            f"initial_starts must be one of {', '.join(INITIAL_STARTS)}, got {value!r}"
        )
    return str(value)


def check_uniform_share(value: object) -> float | str:
    """``value`` as a share ε: a number in [0, 1], or :data:`ADAPTIVE`; else ValueError."""
    if value == ADAPTIVE:
        return ADAPTIVE
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
        raise ValueError(
            f"uniform_share (ε) must be a number in [0, 1] or {ADAPTIVE!r}, got {value!r}"
        )
    return float(value)


class StartCurriculum:
    """PM-based start state selection for on-policy RL (paper Algorithm 1).

    Each iteration: :meth:`sample` starts from the current start distribution (line 2), train on
    the episodes, hand them back with :meth:`observe` (line 4). Every ``update_every`` (= l)
    iterations the PM model is refit on the data of those iterations and the distribution is
    recomputed from the new map and the previous one (lines 5–7).

    Before the first update the starts are the space's initial starts (the task supplies
    them: the goal cell of a maze, the cells around a goal, states near the goal of a finite
    set), except for models that fit before training (the ground-truth map), whose first
    map sets the distribution from the start (docs/paper-settings.md §9).
    ``initial_starts="uniform"`` (beyond the paper) draws them uniformly over the feasible
    starts instead (the free cells of a grid), so that the first map is fit on data from the
    whole space rather than from around the goal alone.

    Map models (``performance.tabular``) are selected over the cells of the grid. Network
    models are selected over ``proposals`` states drawn uniformly over the feasible starts at
    each update (paper §4.4), from the curriculum's own generator ``rng``; ``probabilities``
    then lies over ``candidates``. Any :class:`~startcurriculum.spaces.StartSpace` works with
    a network model; a map model needs one with cells.

    ``uniform_share`` ε (default 0, the paper's methods) mixes uniform starts into whatever the
    selector chooses, at every update and before the first one::

        p(s) = (1 − ε) · p_selector(s) + ε · u(s)

    with u uniform over the free cells (map models), over the proposals (network models,
    themselves uniform draws over the feasible starts), or, before the first update on a space
    without cells, over the feasible starts. A share of uniform starts keeps every region in
    training — what the selector judges solved or hopeless included — so a curriculum cannot
    starve the regions it has left behind (prioritized level replay, ALP-GMM and reverse
    curriculum keep such a share of random or old tasks for the same reason).

    ``uniform_share="adaptive"`` sets ε at each update to the PM model's own estimate of the
    success from uniform starts, ε = Σ_s u(s) · Ĵ(s) (the ``pm_mean`` of :meth:`stats`: the
    mean of Ĵ over the free cells, or over the proposals with Ĵ clipped to [0, 1] and read 0
    at or below 0.01), and to 0 before the first update: all starts are the selector's while
    little is solved, where a uniform start mostly fails and teaches nothing, and uniform
    starts take over as the solved region grows, where they guard it against being forgotten.
    """

    def __init__(
        self,
        space: StartSpace,
        performance: PerformanceModel,
        selector: Selector,
        update_every: int = 5,
        total_iterations: int = 1000,
        proposals: int = 100,
        rng: np.random.Generator | None = None,
        uniform_share: float | str = 0.0,
        initial_starts: str = "space",
    ):
        if update_every <= 0:
            raise ValueError(f"update_every (l) must be positive, got {update_every}")
        if total_iterations <= 0:
            raise ValueError(f"total_iterations must be positive, got {total_iterations}")
        if proposals <= 0:
            raise ValueError(f"proposals must be positive, got {proposals}")
        uniform_share = check_uniform_share(uniform_share)
        initial_starts = check_initial_starts(initial_starts)
        self.space = space
        self.performance = performance
        self.selector = selector
        self.update_every = int(update_every)
        self.total_iterations = int(total_iterations)
        self.proposals = int(proposals)
        #: ε, a number in [0, 1] or ADAPTIVE (:meth:`share`)
        self.uniform_share: float | str = uniform_share
        #: "space" (the space's initial starts before the first update) or "uniform"
        self.initial_starts = initial_starts
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.iteration = 0
        self.updates = 0
        #: proposal states the distribution lies over (None: the grid's cells)
        self.candidates: np.ndarray | None = None
        #: the grid map models select over (None: a space without cells, network models only)
        self.grid = space.cells if performance.tabular or space.cells is not None else None
        shape = (0,) if self.grid is None else self.grid.shape
        self.values = np.zeros(shape)
        self.previous = np.zeros(shape)
        #: before the first update on a grid: uniform over the initial cells (and the share),
        #: or over the free cells
        self.probabilities = np.zeros(0) if self.grid is None else self._initial_probabilities()
        self._begun = False
        #: network models: a frozen copy of the model at the last update (TPG's J_{i-l})
        self._previous_model: PerformanceModel | None = None

    @property
    def extra_steps(self) -> int:
        """Steps outside training are the PM model's (ground-truth maps), counted there."""
        return 0

    # -- Algorithm 1 ------------------------------------------------------------------------
    def begin(self) -> None:
        """Prepare the first distribution; models that fit before training fit now."""
        if self._begun:
            return
        self._begun = True
        if self.performance.fits_before_training:
            self.update()

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n start states s̄₀ drawn from the current distribution."""
        self.begin()
        if self.grid is None and self.candidates is None:
            return self.distribution().sample(n, self.space, rng)
        flat = self.probabilities.ravel()
        picks = rng.choice(flat.size, size=n, p=flat)
        if self.candidates is not None:
            return self.candidates[picks].copy()
        return self._cells().sample_in_cells(picks, rng)

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Record one iteration's episodes; returns True when this iteration updated the PM."""
        self.begin()
        self.performance.observe(batch)
        self.iteration += 1
        if self.iteration % self.update_every == 0:
            self.update()
            return True
        return False

    def update(self) -> None:
        """Refit the PM model and recompute the start distribution now (lines 5–7);
        :meth:`observe` calls it every ``update_every`` iterations."""
        if self.performance.tabular:
            # J_{i-l}: the map in force until now (all zeros before the first update).
            previous = self._map().values.copy() if self.updates else np.zeros(self._cells().shape)
            self.performance.refit()
            self.values = self._map().values
            self.previous = previous
        else:
            self.performance.refit()
            self.candidates = self.space.sample_uniform(self.proposals, self.rng)
            self.values = self.performance.predict(self.candidates)
            # J_{i-l} at the new proposals (TPG): the model frozen at the previous update —
            # not now, since network models are fit on every batch before this point.
            frozen = self._previous_model
            self.previous = (
                frozen.predict(self.candidates) if frozen is not None else np.zeros(self.proposals)
            )
            self._previous_model = self._snapshots().snapshot()
        self.probabilities = self._mixed(self.selector.probabilities(self.context()))
        self.updates += 1

    def share(self) -> float:
        """The share ε of uniform starts now: ``uniform_share``, or where it is
        :data:`ADAPTIVE`, the mean of Ĵ under the uniform distribution (0 before any map)."""
        if self.uniform_share != ADAPTIVE:
            return float(self.uniform_share)
        return self._mean_performance()

    def _mean_performance(self) -> float:
        """Ĵ averaged over the free cells (maps) or over the proposals, clipped to [0, 1]
        and read 0 at or below 0.01 (network models); 0 with no map yet."""
        if self.candidates is None:
            if self.grid is None:
                return 0.0
            return float(self.values[self.grid.free].mean())
        values = np.clip(self.values, 0.0, 1.0)
        return float(np.where(values > 0.01, values, 0.0).mean())

    def _mixed(self, probabilities: np.ndarray) -> np.ndarray:
        """(1 − ε) · probabilities + ε · uniform over the free cells or the proposals."""
        share = self.share()
        if share == 0.0:
            return probabilities
        if self.candidates is None:
            uniform = self._uniform_over_cells()
        else:
            uniform = np.full(probabilities.shape, 1.0 / probabilities.size)
        return (1.0 - share) * probabilities + share * uniform

    def _uniform_over_cells(self) -> np.ndarray:
        """The uniform distribution over the grid's free cells."""
        free = self._cells().free
        return free / free.sum()

    def _initial_probabilities(self) -> np.ndarray:
        """The distribution over the grid before the first update."""
        if self.initial_starts == "uniform":
            return self._uniform_over_cells()
        return self._mixed(self._cells().initial_probabilities())

    def _cells(self) -> GridStartSpace:
        """The grid a distribution over cells lies over."""
        if self.grid is None:
            raise TypeError(f"{type(self.space).__name__} has no cells to select over")
        return self.grid

    def _map(self) -> MapPerformance:
        """The PM model as a map (``tabular`` models give J per cell as ``values``)."""
        if not isinstance(self.performance, MapPerformance):
            raise TypeError(f"{type(self.performance).__name__} is tabular but has no values")
        return self.performance

    def _snapshots(self) -> Snapshots:
        """The PM model as one that freezes copies of itself (network models, for TPG)."""
        if not isinstance(self.performance, Snapshots):
            raise TypeError(
                f"{type(self.performance).__name__} is not tabular but has no snapshot()"
            )
        return self.performance

    def context(self) -> SelectionContext:
        if self.candidates is None:
            return SelectionContext(
                values=self.values,
                previous=self.previous,
                free=self._cells().free,
                iteration=self.iteration,
                total_iterations=self.total_iterations,
            )
        return SelectionContext(
            values=self.values,
            previous=self.previous,
            free=np.ones(self.candidates.shape[0], dtype=bool),
            iteration=self.iteration,
            total_iterations=self.total_iterations,
            candidates=self.candidates,
            predict=self.performance.predict,
            feasible=self.space.is_feasible,
            probe_feasible=getattr(self.space, "probe_feasibility", None),
        )

    def distribution(self) -> StartDistribution:
        """The current start distribution as plain arrays, for sub-environments in other
        processes to draw from (:class:`~startcurriculum.episodes.StartDistribution`)."""
        self.begin()
        if self.grid is None and self.candidates is None:
            share = 1.0 if self.initial_starts == "uniform" else self.share()
            return StartDistribution("initial", uniform_share=share)
        if self.candidates is not None:
            return StartDistribution(
                "states", self.probabilities.ravel().copy(), self.candidates.copy()
            )
        return StartDistribution("cells", self.probabilities.ravel().copy())

    # -- reporting --------------------------------------------------------------------------
    def start_map(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """J and the start distribution now, as the arrays of a map snapshot.

        On a space with cells: ``performance`` and ``probabilities`` over its grid (a network
        model drawn at every free cell's centre, its distribution over proposals binned into
        their cells). On one without: the ``candidates`` the distribution lies over with
        their J and ``probabilities``; before the first update, 1,024 draws from ``rng`` of
        the initial starts, equally likely."""
        grid = self.space.cells
        if grid is None:
            candidates = self.candidates
            if candidates is None:
                candidates = self.sample(1024, rng)
                probabilities = np.full(candidates.shape[0], 1.0 / candidates.shape[0])
            else:
                probabilities = np.asarray(self.probabilities)
            return {
                "candidates": candidates,
                "performance": self.performance.predict(candidates),
                "probabilities": probabilities,
            }
        if self.performance.tabular:
            return {"performance": self._map().values, "probabilities": self.probabilities}
        flat = np.zeros(grid.n_cells)
        flat[grid.free_cells] = self.performance.predict(grid.cell_center(grid.free_cells))
        if self.candidates is not None:
            binned = np.zeros(grid.n_cells)
            np.add.at(binned, grid.cell_index(self.candidates), self.probabilities)
        else:
            binned = self.probabilities.ravel()
        return {"performance": grid.to_grid(flat), "probabilities": grid.to_grid(binned)}

    def stats(self) -> dict[str, float]:
        """Numbers describing the current curriculum, for the metrics table.

        ``pm_mean`` and ``pm_coverage`` (fraction of candidates with J > 0) are over the free
        cells for maps, over the current proposals (J clipped to [0, 1], coverage J > 0.01)
        for network models."""
        if self.candidates is None:
            if self.grid is None:  # initial starts, no map yet
                return {
                    "start_support": 0,
                    "start_entropy": 0.0,
                    "pm_mean": 0.0,
                    "pm_coverage": 0.0,
                }
            p = self.probabilities[self.grid.free]
            values = self.values[self.grid.free]
        else:
            p = self.probabilities
            values = np.clip(self.values, 0.0, 1.0)
            values = np.where(values > 0.01, values, 0.0)
        nonzero = p[p > 0]
        entropy = float(-(nonzero * np.log(nonzero)).sum())
        return {
            "start_support": int(nonzero.size),
            "start_entropy": entropy,
            "pm_mean": self._mean_performance(),
            "pm_coverage": float((values > 0).mean()),
        }

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "begun": self._begun,
            "values": np.array(self.values, copy=True),
            "previous": self.previous.copy(),
            "probabilities": self.probabilities.copy(),
            "candidates": None if self.candidates is None else self.candidates.copy(),
            "rng": self.rng.bit_generator.state,
            "performance": self.performance.state_dict(),
            "previous_model": (
                None if self._previous_model is None else self._previous_model.state_dict()
            ),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self._begun = bool(state["begun"])
        self.previous = np.array(state["previous"], dtype=float)
        self.probabilities = np.array(state["probabilities"], dtype=float)
        self.performance.load_state_dict(state["performance"])
        # Checkpoints written before these keys existed hold a map model only; the fallback
        # must stay lazy, since network models have no ``values``.
        values = state["values"] if "values" in state else self._map().values  # noqa: SIM401
        self.values = np.array(values, dtype=float)
        candidates = state.get("candidates")
        self.candidates = None if candidates is None else np.array(candidates, dtype=float)
        if "rng" in state:
            self.rng.bit_generator.state = state["rng"]
        self._previous_model = None
        if state.get("previous_model") is not None:
            self._previous_model = self._snapshots().snapshot()
            self._previous_model.load_state_dict(state["previous_model"])
