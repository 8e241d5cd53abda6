"""TPG: temporal prediction gain (Graves et al., 2017) as a start selector, paper eq. 9."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from startcurriculum.selection.base import SELECTORS, SelectionContext, boltzmann, normalize

#: η of the grid worlds (docs/paper-settings.md §6); another value names a variant in reports
DEFAULT_TEMPERATURE = 0.2


@dataclass
class TemporalGainSettings:
    temperature: float = field(default=DEFAULT_TEMPERATURE, metadata={"help": "TPG's η"})
    positive_only: bool = field(
        default=True,
        metadata={
            "help": "TPG: Boltzmann over every cell's gain (default: positive gains only, the "
            "paper's footnote 2)",
            "flag": "tpg-all-gains",
        },
    )

    def __post_init__(self) -> None:
        if not self.temperature > 0:
            raise ValueError(f"temperature (η) must be positive, got {self.temperature!r}")


def _tpg_variant(settings: TemporalGainSettings) -> str:
    text = "" if settings.positive_only else " (all gains)"
    if settings.temperature != DEFAULT_TEMPERATURE:
        text += f" (η={settings.temperature:g})"
    return text


@SELECTORS.register(
    "tpg",
    TemporalGainSettings,
    "temporal prediction gain, Boltzmann over J_i − J_{i−l} (eq. 9)",
    variant=_tpg_variant,
)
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
