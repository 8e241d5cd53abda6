"""Algorithm 1 of the paper: the bookkeeping that turns a PM model and a selector into starts."""

from __future__ import annotations

from typing import Any

import numpy as np

from startcurriculum.performance.base import PerformanceModel
from startcurriculum.selection.base import SelectionContext, Selector
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch


class StartCurriculum:
    """PM-based start state selection for on-policy RL (paper Algorithm 1).

    Each iteration: :meth:`sample` starts from the current start distribution (line 2), train on
    the episodes, hand them back with :meth:`observe` (line 4). Every ``update_every`` (= l)
    iterations the PM model is refit on the data of those iterations and the distribution is
    recomputed from the new map and the previous one (lines 5–7).

    Before the first update the starts are the goal cell (uniform inside it on a continuous
    space), except for models that fit before training (the ground-truth map), whose first
    map sets the distribution from the start (reference §9).
    """

    def __init__(
        self,
        space: GridStartSpace,
        performance: PerformanceModel,
        selector: Selector,
        update_every: int = 5,
        total_iterations: int = 1000,
    ):
        if update_every <= 0:
            raise ValueError(f"update_every (l) must be positive, got {update_every}")
        if total_iterations <= 0:
            raise ValueError(f"total_iterations must be positive, got {total_iterations}")
        self.space = space
        self.performance = performance
        self.selector = selector
        self.update_every = int(update_every)
        self.total_iterations = int(total_iterations)
        self.iteration = 0
        self.updates = 0
        self.previous = np.zeros(space.shape)
        self.probabilities = np.zeros(space.shape)
        self.probabilities[space.goal] = 1.0
        self._begun = False

    # -- Algorithm 1 ------------------------------------------------------------------------
    def begin(self) -> None:
        """Prepare the first distribution; models that fit before training fit now."""
        if self._begun:
            return
        self._begun = True
        if self.performance.fits_before_training:
            self._update()

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n start states s̄₀ drawn from the current distribution."""
        self.begin()
        flat = self.probabilities.ravel()
        cells = rng.choice(flat.size, size=n, p=flat)
        return self.space.sample_in_cells(cells, rng)

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Record one iteration's episodes; returns True when this iteration updated the PM."""
        self.begin()
        self.performance.observe(batch)
        self.iteration += 1
        if self.iteration % self.update_every == 0:
            self._update()
            return True
        return False

    def _update(self) -> None:
        # J_{i-l}: the map in force until now (all zeros before the first update).
        previous = self.performance.values.copy() if self.updates else np.zeros(self.space.shape)
        self.performance.refit()
        self.previous = previous
        self.probabilities = self.selector.probabilities(self.context())
        self.updates += 1

    def context(self) -> SelectionContext:
        return SelectionContext(
            values=self.performance.values,
            previous=self.previous,
            free=self.space.free,
            iteration=self.iteration,
            total_iterations=self.total_iterations,
        )

    # -- reporting --------------------------------------------------------------------------
    def stats(self) -> dict[str, float]:
        """Numbers describing the current curriculum, for the metrics table."""
        p = self.probabilities[self.space.free]
        nonzero = p[p > 0]
        entropy = float(-(nonzero * np.log(nonzero)).sum())
        values = self.performance.values[self.space.free]
        return {
            "start_support": int(nonzero.size),
            "start_entropy": entropy,
            "pm_mean": float(values.mean()),
            "pm_coverage": float((values > 0).mean()),
        }

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "begun": self._begun,
            "previous": self.previous.copy(),
            "probabilities": self.probabilities.copy(),
            "performance": self.performance.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self._begun = bool(state["begun"])
        self.previous = np.array(state["previous"], dtype=float)
        self.probabilities = np.array(state["probabilities"], dtype=float)
        self.performance.load_state_dict(state["performance"])
