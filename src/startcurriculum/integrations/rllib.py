"""Drive a start-state curriculum from RLlib (Ray's RL library, its new API stack).

Each environment is a :class:`~startcurriculum.integrations.gymnasium.CurriculumWrapper`
(built by the env creator RLlib calls in every EnvRunner). The callback class that
:func:`curriculum_callback` makes runs in every EnvRunner and in the driver:

- in an EnvRunner, ``on_episode_end`` takes the :class:`FinishedEpisode` the wrapper put into
  the episode's last info and keeps it in its process;
- in the driver, after every training iteration (``on_train_result``; one iteration = one
  iteration of Algorithm 1, so ``update_every`` counts ``train()`` calls), it fetches the kept
  episodes from every EnvRunner (``foreach_env_runner``), hands them to the curriculum, sends
  the new start distribution to every sub-env of every EnvRunner when it changed (the vector
  env's ``call("set_start_distribution", ...)``), and puts the curriculum's statistics into
  the result under ``"curriculum"``.

The curriculum lives in the driver; EnvRunners hold plain arrays. EnvRunners that RLlib
restarts after a failure begin from the space's initial starts until the next change.

Ray and RLlib are imported only by this module (``pip install "startcurriculum[rllib]"``).
RLlib 2.61 pins Gymnasium 1.2.2; the repository's ``make install`` installs RLlib's other
dependencies beside the newer Gymnasium the package is tested under, and the tests run it so.
"""

from __future__ import annotations

import uuid
from typing import TYPE_CHECKING, Any

import numpy as np
from ray.rllib.callbacks.callbacks import RLlibCallback

from startcurriculum.errors import UserError
from startcurriculum.integrations.gymnasium import (
    EPISODE_KEY,
    CurriculumWrapper,
    EpisodeCollector,
    FinishedEpisode,
    distribution_of,
)

if TYPE_CHECKING:
    from ray.rllib.algorithms.algorithm import Algorithm
    from ray.rllib.env.env_runner import EnvRunner
    from ray.rllib.env.env_runner_group import EnvRunnerGroup

__all__ = ["CurriculumWrapper", "curriculum_callback"]

#: finished episodes kept in this process until the driver fetches them, per callback class
_KEPT: dict[str, list[FinishedEpisode]] = {}


# The callback class is made inside a function, so Ray ships it to the EnvRunners by value,
# globals and all: its methods reach this process's store only through these module-level
# functions, which travel by reference.
def _keep(token: str, episode: FinishedEpisode) -> None:
    _KEPT.setdefault(token, []).append(episode)


def _take(token: str) -> list[FinishedEpisode]:
    """The episodes this process kept for ``token``, handed over once."""
    return _KEPT.pop(token, [])


def _runners(algorithm: Algorithm) -> EnvRunnerGroup:
    group = algorithm.env_runner_group
    if group is None:
        raise UserError("the algorithm has no EnvRunners to send starts to or fetch episodes from")
    return group


def curriculum_callback(curriculum: Any, seed: int = 0) -> type[RLlibCallback]:
    """An RLlib callback class that drives ``curriculum`` (a
    :class:`~startcurriculum.StartCurriculum` or any start generator) from the driver:
    ``PPOConfig().callbacks(curriculum_callback(curriculum))``. ``seed`` seeds the draws that
    describe a non-curriculum generator's distribution. The ``curriculum`` object you pass is
    the one the driver updates, so it can be inspected during and after training."""
    token = uuid.uuid4().hex

    def fetch(runner: EnvRunner) -> list[FinishedEpisode]:
        return _take(token)

    class StartCurriculumCallback(RLlibCallback):
        """Algorithm 1 around an RLlib algorithm (see :mod:`startcurriculum.integrations.rllib`)."""

        def __init__(self) -> None:
            super().__init__()
            self.curriculum = curriculum
            self.updates = 0
            self.collector = EpisodeCollector(curriculum.space)
            self._rng = np.random.default_rng(seed)

        def on_episode_end(self, *, episode: Any, **kwargs: Any) -> None:
            info = episode.get_infos(-1)
            finished = info.get(EPISODE_KEY) if isinstance(info, dict) else None
            if finished is not None:
                _keep(token, finished)

        def on_algorithm_init(self, *, algorithm: Algorithm, **kwargs: Any) -> None:
            self._push(algorithm)

        def on_train_result(self, *, algorithm: Algorithm, result: dict, **kwargs: Any) -> None:
            for episodes in _runners(algorithm).foreach_env_runner(fetch):
                for episode in episodes:
                    self.collector.add(episode)
            stats: dict[str, float] = {"updates": float(self.updates)}
            if self.collector.pending:
                batch = self.collector.batch()
                if self.curriculum.observe(batch):
                    self.updates += 1
                    self._push(algorithm)
                stats = {
                    **self.curriculum.stats(),
                    "train_success": batch.success_rate,
                    "episodes": float(batch.num_episodes),
                    "updates": float(self.updates),
                }
            result["curriculum"] = stats

        def _push(self, algorithm: Algorithm) -> None:
            distribution = distribution_of(self.curriculum, self._rng)

            def send(runner: EnvRunner) -> None:
                env = getattr(runner, "env", None)  # the driver's local runner may have none
                if env is not None:  # RLlib's wrapper around the vector env has no call()
                    env.unwrapped.call("set_start_distribution", distribution)

            _runners(algorithm).foreach_env_runner(send)

    return StartCurriculumCallback
