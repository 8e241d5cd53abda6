"""GS: good starts (Florensa et al., 2017), paper eq. 7."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from startcurriculum.selection.base import SELECTORS, SelectionContext, normalize


@dataclass
class GoodStartsSettings:
    low: float = field(default=0.1, metadata={"help": "GS: keep cells with J above this"})
    high: float = field(default=0.9, metadata={"help": "GS: keep cells with J below this"})

    def __post_init__(self) -> None:
        if not 0.0 <= self.low < self.high <= 1.0:
            raise ValueError(f"GS needs 0 <= low < high <= 1, got {self.low}, {self.high}")


@SELECTORS.register("gs", GoodStartsSettings, "good starts: uniform over a < J < b (eq. 7)")
class GoodStarts:
    """P(s₀ = s) ∝ 𝟙[a < J(s) < b] (eq. 7): uniform over cells of intermediate difficulty.

    Both inequalities are strict, as in the released implementation (docs/paper-settings.md §6); a
    = 0.1 and b = 0.9 in the paper.
    """

    name = "gs"

    def __init__(self, low: float = 0.1, high: float = 0.9):
        if not 0.0 <= low < high <= 1.0:
            raise ValueError(f"good-starts thresholds need 0 <= low < high <= 1, got {low}, {high}")
        self.low = float(low)
        self.high = float(high)

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        values = context.values
        good = (values > self.low) & (values < self.high)
        return normalize(good.astype(float), context.free)
