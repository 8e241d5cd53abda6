"""The learner: policies, batched rollouts and TRPO (Schulman et al. 2015).

This is the only subpackage that imports torch, and only when one of its torch-backed names is
used: ``TRPOConfig`` (``startcurriculum.rl.config``) is plain Python, so a run's configuration
is read without torch; ``import startcurriculum`` never imports it.
"""

from __future__ import annotations

import importlib
from typing import Any

from startcurriculum.rl.config import TRPOConfig

_LAZY = {
    "CategoricalPolicy": "policies",
    "DistParams": "policies",
    "GaussianPolicy": "policies",
    "Policy": "policies",
    "ValueFunction": "policies",
    "distinct_rows": "policies",
    "make_policy": "policies",
    "mlp": "policies",
    "Rollout": "rollout",
    "collect": "rollout",
    "run_episodes": "rollout",
    "concat_rollouts": "batches",
    "episode_major": "batches",
    "last_step_rewards": "batches",
    "rollout_from_log": "batches",
    "rollout_head": "batches",
    "TRPO": "trpo",
    "conjugate_gradient": "trpo",
    "gae": "trpo",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'startcurriculum.rl' has no attribute {name!r}")
    return getattr(importlib.import_module(f"startcurriculum.rl.{module}"), name)


__all__ = ["TRPOConfig", *_LAZY]
