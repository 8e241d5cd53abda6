"""The learner: policies, batched rollouts and TRPO (Schulman et al. 2015).

This is the only subpackage that imports torch; ``import startcurriculum`` never does.
"""

from startcurriculum.rl.batches import (
    concat_rollouts,
    episode_major,
    last_step_rewards,
    rollout_from_log,
    rollout_head,
)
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
    "concat_rollouts",
    "conjugate_gradient",
    "distinct_rows",
    "episode_major",
    "gae",
    "last_step_rewards",
    "make_policy",
    "mlp",
    "rollout_from_log",
    "rollout_head",
    "run_episodes",
]
