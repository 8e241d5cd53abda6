"""Start selection policies: a distribution over candidate starts computed from J (eq. 5)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from startcurriculum.registry import Registry

#: the start selection policies by name (``--curriculum``); options in ``selector_options``
SELECTORS: Registry[Selector] = Registry("selector", "selector_options", by_fields=True)


@dataclass(frozen=True)
class SelectionContext:
    """What a selector may look at when the curriculum recomputes the start distribution.

    The candidates are either the cells of a grid (map models) or proposal states drawn
    uniformly over the feasible starts (network models). ``values`` is the current performance
    J_i at the candidates (0 on walls), ``previous`` J_{i-l} at the same candidates (all zeros
    before the first update), ``free`` the feasibility mask, ``iteration`` the number of TRPO
    iterations done and ``total_iterations`` the planned length of the run.

    For proposals, ``candidates`` holds the states (n, d), ``predict`` evaluates J at
    arbitrary states and ``feasible`` tells which states are valid starts, so that a selector
    can probe J around a candidate (SG with a network, eq. 11).
    """

    values: np.ndarray
    previous: np.ndarray
    free: np.ndarray
    iteration: int
    total_iterations: int
    candidates: np.ndarray | None = None
    predict: Callable[[np.ndarray], np.ndarray] | None = None
    feasible: Callable[[np.ndarray], np.ndarray] | None = None
    #: ``(candidates, Δ) -> (n · 2d,) bool``: ``feasible`` of the probes
    #: :func:`~startcurriculum.selection.probes.probe_states`, where the space answers it faster
    #: (:meth:`~startcurriculum.spaces.FiniteStartSet.probe_feasibility`)
    probe_feasible: Callable[[np.ndarray, float], np.ndarray] | None = None

    @property
    def on_grid(self) -> bool:
        return self.candidates is None


class Selector(Protocol):
    """P(s₀ = cell) for every cell of the grid: non-negative, summing to 1, zero on walls."""

    name: str

    def probabilities(self, context: SelectionContext) -> np.ndarray: ...


def normalize(scores: np.ndarray, free: np.ndarray) -> np.ndarray:
    """p ∝ scores over free cells; uniform over free cells when every score there is zero.

    Negative, NaN or wall scores never receive probability.
    """
    scores = np.where(free & np.isfinite(scores), np.maximum(scores, 0.0), 0.0)
    total = scores.sum()
    if total <= 0.0:
        scores = free.astype(float)
        total = scores.sum()
    return scores / total


def boltzmann(energy: np.ndarray, mask: np.ndarray, temperature: float) -> np.ndarray:
    """p ∝ exp(energy / temperature) over ``mask``, shifted by the maximum for stability."""
    if not mask.any():
        return np.zeros(energy.shape)
    scaled = np.where(mask, energy / temperature, -np.inf)
    weights = np.exp(scaled - scaled[mask].max())
    return weights
