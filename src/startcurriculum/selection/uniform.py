"""UST: uniform start selection, the baseline of every experiment."""

from __future__ import annotations

import numpy as np

from startcurriculum.selection.base import SelectionContext, normalize


class Uniform:
    """P(s₀ = s) = 1 / |S̄| over the feasible cells, whatever J says."""

    name = "ust"

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        return normalize(np.zeros(context.free.shape), context.free)
