"""The learner: policies, batched rollouts and TRPO (Schulman et al. 2015).

This is the only subpackage that imports torch; ``import startcurriculum`` never does.
"""

from startcurriculum.rl.policies import (
    CategoricalPolicy,
    DistParams,
    GaussianPolicy,
    Policy,
    ValueFunction,
    distinct_rows,
    make_policy,
    mlp,
)
from startcurriculum.rl.rollout import Rollout, collect, run_episodes
from startcurriculum.rl.trpo import TRPO, TRPOConfig, conjugate_gradient, gae

__all__ = [
    "TRPO",
    "CategoricalPolicy",
    "DistParams",
    "GaussianPolicy",
    "Policy",
    "Rollout",
    "TRPOConfig",
    "ValueFunction",
    "collect",
    "conjugate_gradient",
    "distinct_rows",
    "gae",
    "make_policy",
    "mlp",
    "run_episodes",
]
