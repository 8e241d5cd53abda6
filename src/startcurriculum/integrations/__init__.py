"""A curriculum on environments and learners that are not ours: Gymnasium, Stable-Baselines3.

``integrations.gymnasium`` needs Gymnasium only; ``integrations.sb3`` imports
Stable-Baselines3 (the ``sb3`` extra).
"""

from startcurriculum.integrations.gymnasium import (
    CurriculumWrapper,
    EpisodeCollector,
    FinishedEpisode,
    distribution_of,
)

__all__ = ["CurriculumWrapper", "EpisodeCollector", "FinishedEpisode", "distribution_of"]
