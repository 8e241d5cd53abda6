"""Drive a start-state curriculum from a Stable-Baselines3 learner (PPO, sb3-contrib's TRPO, ...).

The environments are wrapped in :class:`~startcurriculum.integrations.gymnasium.CurriculumWrapper`
(inside each sub-env, so ``SubprocVecEnv`` works too); :class:`CurriculumCallback` runs in the
learner's process: it collects the finished episodes from the step infos, hands them to the
curriculum once per rollout (one rollout = one iteration of Algorithm 1, so ``update_every``
counts rollouts), sends the new start distribution to every sub-env when it changed, and
logs the curriculum's statistics (``curriculum/start_entropy``, ``curriculum/pm_coverage``,
``curriculum/pm_mean``, ...) through SB3's logger, so they reach TensorBoard.

Stable-Baselines3 is imported only by this module.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from startcurriculum.errors import UserError
from startcurriculum.integrations.gymnasium import (
    CurriculumWrapper,
    EpisodeCollector,
    distribution_of,
)

__all__ = ["CurriculumCallback", "CurriculumWrapper"]


class CurriculumCallback(BaseCallback):
    """Algorithm 1 around an SB3 learner: episodes in after every rollout, starts out.

    Parameters
    ----------
    curriculum:
        A :class:`~startcurriculum.StartCurriculum` (or any start generator).
    seed:
        Seeds the draws that describe a non-curriculum generator's distribution.
    """

    def __init__(self, curriculum: Any, seed: int = 0, verbose: int = 0):
        super().__init__(verbose)
        self.curriculum = curriculum
        self.collector = EpisodeCollector(curriculum.space)
        self._rng = np.random.default_rng(seed)
        self.updates = 0

    def _push(self) -> None:
        distribution = distribution_of(self.curriculum, self._rng)
        self.training_env.env_method("set_start_distribution", distribution)

    def _on_training_start(self) -> None:
        env = self.training_env
        if not env.has_attr("set_start_distribution"):
            raise UserError(
                "the training env's sub-envs are not wrapped in CurriculumWrapper: wrap each "
                "env (make_vec_env's wrapper_class, or the env factory)"
            )
        for index in range(env.num_envs):
            env.env_method("set_source", index, indices=[index])
        self._push()

    def _on_step(self) -> bool:
        self.collector.add_infos(self.locals["infos"])
        return True

    def _on_rollout_end(self) -> None:
        if self.collector.pending == 0:
            return
        batch = self.collector.batch()
        if self.curriculum.observe(batch):
            self.updates += 1
            self._push()
        for key, value in self.curriculum.stats().items():
            self.logger.record(f"curriculum/{key}", value)
        self.logger.record("curriculum/train_success", batch.success_rate)
        self.logger.record("curriculum/updates", self.updates)
