"""Start generators that are not a PM model plus a selector: RC, ASP, SAGG-RIAC, ALP-GMM,
reverse along a demonstration, PLR, VDS.

They plug into the training loop at the same seam as :class:`~startcurriculum.StartCurriculum`
(see :class:`~startcurriculum.baselines.base.StartGenerator`).
"""

from startcurriculum.baselines.base import BASELINES, StartGenerator

# The registration order is the order names are listed in.
# isort: off
from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum
from startcurriculum.baselines.sagg_riac import SaggRiac
from startcurriculum.baselines.alp_gmm import AlpGmm
from startcurriculum.baselines.demo_reverse import DemoReverse
from startcurriculum.baselines.plr import PrioritizedReplay
from startcurriculum.baselines.vds import ValueDisagreement
from startcurriculum.baselines.self_play import AsymmetricSelfPlay
from startcurriculum.baselines.self_play_rc import AsymmetricSelfPlayRC

# isort: on

__all__ = [
    "BASELINES",
    "AlpGmm",
    "AsymmetricSelfPlay",
    "AsymmetricSelfPlayRC",
    "DemoReverse",
    "PrioritizedReplay",
    "ReverseCurriculum",
    "SaggRiac",
    "StartGenerator",
    "ValueDisagreement",
]
