"""UST: uniform start selection, the baseline of every experiment."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from startcurriculum.selection.base import SELECTORS, SelectionContext, normalize


@dataclass
class UniformSettings:
    """UST has no settings."""


@SELECTORS.register(
    "ust",
    UniformSettings,
    "uniform starts over the feasible space",
    label=lambda settings: "UST",
    tags=("ignores-performance",),
)
class Uniform:
    """P(s₀ = s) = 1 / |S̄| over the feasible cells, whatever J says."""

    name = "ust"

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        return normalize(np.zeros(context.free.shape), context.free)
