"""Performance measure models J(s̄): the PMM, ground-truth maps, and the visited variant."""

from startcurriculum.performance.base import PerformanceModel, count_visits, ratio_map
from startcurriculum.performance.map import PerformanceMap
from startcurriculum.performance.truth import GroundTruthMap, VisitedMap

__all__ = [
    "GroundTruthMap",
    "PerformanceMap",
    "PerformanceModel",
    "VisitedMap",
    "count_visits",
    "ratio_map",
]
