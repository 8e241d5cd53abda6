"""startcurriculum: performance-based start-state curricula for reinforcement learning.

The core (start spaces, performance models, selection policies, the curriculum, the
registries) needs numpy alone; the tasks (``startcurriculum.envs``) need gymnasium, the learner
(``startcurriculum.rl``) torch. Where gymnasium is installed, importing the package registers
the Gymnasium ids ``startcurriculum/DiscreteMaze-v0``.
"""

from startcurriculum import _sources  # noqa: F401  (first: the sources as imported)
from startcurriculum.curriculum import StartCurriculum
from startcurriculum.episodes import (
    EpisodeRecorder,
    StartDistribution,
    StartQueue,
    StartQueues,
    TrajectoryBatch,
    check_batch,
)
from startcurriculum.errors import UserError
from startcurriculum.performance import GroundTruthMap, PerformanceMap, VisitedMap
from startcurriculum.selection import (
    GoodStarts,
    SelfPaced,
    SpatialGradient,
    TemporalGain,
    Uniform,
    make_selector,
)
from startcurriculum.spaces import BoxStartSpace, FiniteStartSet, GridStartSpace, StartSpace

__version__ = "0.1.0"

try:
    from startcurriculum.envs.registration import register_envs
except ModuleNotFoundError as missing:  # the core works without gymnasium; the tasks do not
    if missing.name != "gymnasium":
        raise
else:
    register_envs()

__all__ = [
    "BoxStartSpace",
    "EpisodeRecorder",
    "FiniteStartSet",
    "GoodStarts",
    "GridStartSpace",
    "GroundTruthMap",
    "PerformanceMap",
    "SelfPaced",
    "SpatialGradient",
    "StartCurriculum",
    "StartDistribution",
    "StartQueue",
    "StartQueues",
    "StartSpace",
    "TemporalGain",
    "TrajectoryBatch",
    "Uniform",
    "UserError",
    "VisitedMap",
    "check_batch",
    "make_selector",
]
