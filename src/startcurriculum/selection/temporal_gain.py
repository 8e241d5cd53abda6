"""TPG: temporal prediction gain (Graves et al., 2017) as a start selector, paper eq. 9."""

from __future__ import annotations

import numpy as np

from startcurriculum.selection.base import SelectionContext, boltzmann, normalize


class TemporalGain:
    """P(s₀ = s) ∝ exp((J_i(s) − J_{i−l}(s)) / η) (eq. 9).

    By default only cells with a positive gain are candidates (the paper's footnote 2); with
    none, uniform. η = 0.2 in the grid worlds, 1.0 for the MuJoCo mazes.
    """

    name = "tpg"

    def __init__(self, temperature: float = 0.2, positive_only: bool = True):
        if temperature <= 0:
            raise ValueError(f"TPG temperature must be positive, got {temperature}")
        self.temperature = float(temperature)
        self.positive_only = bool(positive_only)

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        gain = context.values - context.previous
        mask = context.free & (gain > 0) if self.positive_only else context.free
        return normalize(boltzmann(gain, mask, self.temperature), context.free)
