"""Start selection policies: a distribution over candidate starts computed from J (eq. 5)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class SelectionContext:
    """What a selector may look at when the curriculum recomputes the start distribution.

    ``values`` is the current performance map J_i over the grid (0 on walls), ``previous`` the
    map of the previous update J_{i-l} (all zeros before the first), ``free`` the feasibility
    mask, ``iteration`` the number of TRPO iterations done and ``total_iterations`` the planned
    length of the run.
    """

    values: np.ndarray
    previous: np.ndarray
    free: np.ndarray
    iteration: int
    total_iterations: int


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
