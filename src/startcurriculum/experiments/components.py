"""The parts a run combines, by name: the task, the PM model, the selector or a baseline.

Every kind has its registry (tasks :mod:`startcurriculum.envs.registry`, selectors
:data:`~startcurriculum.selection.SELECTORS`, PM models
:data:`~startcurriculum.performance.PERFORMANCE_MODELS`, baselines
:data:`~startcurriculum.baselines.BASELINES`); this module builds the run's from its
:class:`~startcurriculum.experiments.config.TrainConfig`, which names them and holds their
settings.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.baselines.base import BASELINES, StartGenerator
from startcurriculum.curriculum import StartCurriculum
from startcurriculum.envs.base import VectorTask
from startcurriculum.envs.registry import make_task
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.performance.base import PerformanceModel
from startcurriculum.registry import BuildContext
from startcurriculum.selection import SELECTORS
from startcurriculum.selection.base import Selector
from startcurriculum.spaces import StartSpace

if TYPE_CHECKING:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.rl.policies import ValueFunction


def make_env(config: TrainConfig) -> VectorTask:
    """A fresh task of the run (the learner's, the evaluation's, a baseline's walks)."""
    return make_task(config.task, config.task_options)


def build_context(
    config: TrainConfig,
    space: StartSpace,
    value_fn: ValueFunction | None = None,
    env: VectorTask | None = None,
    rng: np.random.Generator | None = None,
    rollout: Callable[[np.ndarray], TrajectoryBatch] | None = None,
) -> BuildContext:
    """What the run's components may need of it (a :class:`BuildContext`)."""
    return BuildContext(
        space=space,
        seed=config.seed,
        update_every=config.update_every,
        trpo=config.trpo,
        make_env=lambda: make_env(config),
        value_fn=value_fn,
        env=env,
        rng=rng,
        rollout=rollout,
    )


def make_performance(
    config: TrainConfig,
    space: StartSpace,
    value_fn: ValueFunction | None = None,
    env: VectorTask | None = None,
    rollout: Callable[[np.ndarray], TrajectoryBatch] | None = None,
) -> PerformanceModel:
    """The run's PM model; ``critic`` reads the learner's ``value_fn`` through ``env``, the
    ground-truth map runs ``rollout``."""
    context = build_context(config, space, value_fn=value_fn, env=env, rollout=rollout)
    model: PerformanceModel = PERFORMANCE_MODELS.build(
        config.performance, config.performance_options, context
    )
    return model


def make_selector(config: TrainConfig) -> Selector:
    """The run's start selection policy."""
    selector: Selector = SELECTORS.build(config.curriculum, config.selector_options)
    return selector


def make_baseline(
    config: TrainConfig,
    space: StartSpace,
    rng: np.random.Generator,
    env: VectorTask | None = None,
) -> StartGenerator:
    """The run's baseline start generator, drawing from ``rng`` (``env``: the run's task, for
    a baseline that asks it, e.g. for its demonstration)."""
    generator: StartGenerator = BASELINES.build(
        config.curriculum, config.baseline_options, build_context(config, space, env=env, rng=rng)
    )
    return generator


def make_generator(
    config: TrainConfig,
    space: StartSpace,
    rng: np.random.Generator,
    value_fn: ValueFunction | None = None,
    env: VectorTask | None = None,
    rollout: Callable[[np.ndarray], TrajectoryBatch] | None = None,
) -> tuple[StartGenerator, PerformanceModel | None, PerformanceModel | None]:
    """The run's start generator drawing from ``rng``, its PM model, and the PM model the
    loop must feed itself, if any: ``(generator, performance, side_map)``.

    A selector makes a :class:`~startcurriculum.StartCurriculum` over the run's PM model,
    which it feeds. A baseline proposes starts itself; on a space with cells it keeps the
    run's PM model (a "side-map" one) beside it, fed by the loop, for the maps of J."""
    if config.baseline:
        side_map = make_performance(config, space) if space.cells is not None else None
        return make_baseline(config, space, rng, env), side_map, side_map
    performance = make_performance(config, space, value_fn, env, rollout)
    curriculum = StartCurriculum(
        space,
        performance,
        make_selector(config),
        update_every=config.update_every,
        total_iterations=config.iterations,
        proposals=config.proposals,
        rng=rng,
        uniform_share=config.uniform_share,
        initial_starts=config.initial_starts,
    )
    return curriculum, performance, None
