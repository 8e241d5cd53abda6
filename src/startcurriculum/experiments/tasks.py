"""The tasks a run can train on, by name, and the PM models and selectors they combine with."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from startcurriculum.envs.continuous_maze import ContinuousMaze
from startcurriculum.envs.discrete_maze import DiscreteMaze
from startcurriculum.performance import GroundTruthMap, PerformanceMap, VisitedMap
from startcurriculum.performance.base import PerformanceModel
from startcurriculum.selection import GoodStarts, SelfPaced, SpatialGradient, TemporalGain, Uniform
from startcurriculum.selection.base import Selector
from startcurriculum.spaces import GridStartSpace


def _discrete_maze(config: Any) -> DiscreteMaze:
    return DiscreteMaze(layout=config.layout, horizon=config.horizon)


def _continuous_maze(config: Any) -> ContinuousMaze:
    return ContinuousMaze(
        layout=config.layout,
        horizon=config.horizon,
        asymmetric=config.asymmetric,
        asymmetry=config.asymmetry,
    )


#: task name → factory building a fresh vectorized environment from a TrainConfig
TASKS: dict[str, Callable[[Any], Any]] = {
    "maze-discrete": _discrete_maze,
    "maze-continuous": _continuous_maze,
}


def make_env(config: Any) -> Any:
    return TASKS[config.task](config)


def _reverse_curriculum(
    config: Any, space: GridStartSpace, walk_env: Any, rng: np.random.Generator
) -> Any:
    from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum

    return ReverseCurriculum(space, walk_env, update_every=config.update_every, rng=rng)


def learner_trpo_config(config: Any) -> Any:
    """TRPO's settings from a run's :class:`LearnerConfig` (for the learner and for Alice)."""
    from startcurriculum.rl import TRPOConfig

    learner = config.learner
    return TRPOConfig(
        batch_size=learner.batch_size,
        max_kl=learner.max_kl,
        damping=learner.damping,
        hidden=learner.hidden,
        discount=learner.discount,
        gae_lambda=learner.gae_lambda,
        cg_iters=learner.cg_iters,
        line_search_steps=learner.line_search_steps,
        accept_ratio=learner.accept_ratio,
        critic_iters=learner.critic_iters,
        normalize_advantages=learner.normalize_advantages,
    )


def _self_play(config: Any, space: GridStartSpace, env: Any, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.self_play import AsymmetricSelfPlay

    return AsymmetricSelfPlay(
        space,
        env,
        policy_hidden=config.learner.hidden,
        update_every=config.update_every,
        trpo_config=learner_trpo_config(config),
        rng=rng,
    )


def _self_play_rc(config: Any, space: GridStartSpace, env: Any, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.self_play import AsymmetricSelfPlayRC

    return AsymmetricSelfPlayRC(
        space,
        env,
        make_env(config),
        policy_hidden=config.learner.hidden,
        update_every=config.update_every,
        trpo_config=learner_trpo_config(config),
        rng=rng,
    )


def _sagg_riac(config: Any, space: GridStartSpace, walk_env: Any, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.sagg_riac import SaggRiac

    return SaggRiac(space, update_every=config.update_every, rng=rng)


#: curriculum name → factory (config, space, walk_env, rng) → StartGenerator, for the
#: baselines that are not a PM model plus a selector
BASELINES: dict[str, Callable[[Any, GridStartSpace, Any, np.random.Generator], Any]] = {
    "rc": _reverse_curriculum,
    "asp": _self_play,
    "asp-rc": _self_play_rc,
    "sagg-riac": _sagg_riac,
}


def make_performance(
    config: Any, space: GridStartSpace, value_fn: Any = None, env: Any = None
) -> PerformanceModel:
    """The PM model of a run; ``critic`` reads the learner's ``value_fn`` through ``env``."""
    if config.performance == "pmm":
        return PerformanceMap(space, goal_value=config.pmm_goal_value)
    if config.performance == "pmn":
        from startcurriculum.performance.network import StartValueNetwork

        return StartValueNetwork(
            space, hidden=config.learner.hidden, fit_iters=config.pmn_fit_iters
        )
    if config.performance == "critic":
        from startcurriculum.performance.network import CriticPerformance

        return CriticPerformance(space, value_fn, env.observe)
    # Its own stream for in-cell start offsets (continuous spaces), derived from the seed.
    rng = np.random.default_rng([config.seed, 2, 1])
    truth = GroundTruthMap(space, rollouts_per_cell=config.truth_rollouts, rng=rng)
    if config.performance == "truth":
        return truth
    return VisitedMap(truth)


def make_selector_for(config: Any) -> Selector:
    if config.curriculum == "ust":
        return Uniform()
    if config.curriculum == "gs":
        return GoodStarts(config.gs_low, config.gs_high)
    if config.curriculum == "spcrl":
        return SelfPaced()
    if config.curriculum == "tpg":
        return TemporalGain(config.tpg_temperature, config.tpg_positive_only)
    return SpatialGradient(config.sg_half_one_sided, delta=config.sg_delta)
