"""Start selection policies, each a probability vector over the cells of the start space."""

from startcurriculum.errors import UserError
from startcurriculum.selection.base import SelectionContext, Selector, normalize
from startcurriculum.selection.good_starts import GoodStarts
from startcurriculum.selection.self_paced import SelfPaced, self_paced_temperature
from startcurriculum.selection.spatial_gradient import (
    SpatialGradient,
    grid_gradient_norm,
    probe_gradient_norm,
)
from startcurriculum.selection.temporal_gain import TemporalGain
from startcurriculum.selection.uniform import Uniform

SELECTORS: dict[str, type] = {
    "ust": Uniform,
    "gs": GoodStarts,
    "spcrl": SelfPaced,
    "tpg": TemporalGain,
    "sg": SpatialGradient,
}


def make_selector(name: str, **options: object) -> Selector:
    """A selector by its short name (``ust``, ``gs``, ``spcrl``, ``tpg``, ``sg``)."""
    try:
        cls = SELECTORS[name]
    except KeyError:
        valid = ", ".join(SELECTORS)
        raise UserError(f"unknown curriculum {name!r}; valid are: {valid}") from None
    return cls(**options)


__all__ = [
    "SELECTORS",
    "GoodStarts",
    "SelectionContext",
    "Selector",
    "SelfPaced",
    "SpatialGradient",
    "TemporalGain",
    "Uniform",
    "grid_gradient_norm",
    "make_selector",
    "normalize",
    "probe_gradient_norm",
    "self_paced_temperature",
]
