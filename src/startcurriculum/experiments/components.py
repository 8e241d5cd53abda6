"""The parts a run combines, by name: the task, the PM model, the selector or a baseline.

Tasks come from the registry (:mod:`startcurriculum.envs.registry`); this module only builds
the curriculum's side from a :class:`~startcurriculum.experiments.config.TrainConfig`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from startcurriculum.envs.base import VectorTask
from startcurriculum.envs.registry import get_task, make_task
from startcurriculum.performance import GroundTruthMap, PerformanceMap, VisitedMap
from startcurriculum.performance.base import PerformanceModel
from startcurriculum.selection import GoodStarts, SelfPaced, SpatialGradient, TemporalGain, Uniform
from startcurriculum.selection.base import Selector
from startcurriculum.spaces import StartSpace


def make_env(config: Any) -> VectorTask:
    """A fresh task of the run (the learner's, the evaluation's, a baseline's walks)."""
    return make_task(config.task, config.task_options)


def baseline_settings(config: Any, name: str) -> dict[str, Any]:
    """The task's constants for baseline ``name``: the ``baselines`` class attribute of the
    task's settings dataclass (``{"rc": {"n_new": 200, ...}}``), empty when it has none, so
    that a task keeps its own RC / SAGG-RIAC budgets (the point maze's N_new = 200, ...)."""
    table = getattr(get_task(config.task).settings, "baselines", None) or {}
    return dict(table.get(name, {}))


def _reverse_curriculum(config: Any, space: StartSpace, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum

    return ReverseCurriculum(
        space,
        make_env(config),
        update_every=config.update_every,
        rng=rng,
        **baseline_settings(config, "rc"),
    )


def _self_play(config: Any, space: StartSpace, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.self_play import AsymmetricSelfPlay

    return AsymmetricSelfPlay(
        space,
        make_env(config),
        policy_hidden=config.trpo.hidden,
        update_every=config.update_every,
        trpo_config=config.trpo,
        rng=rng,
        **baseline_settings(config, "asp"),
    )


def _self_play_rc(config: Any, space: StartSpace, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.self_play import AsymmetricSelfPlayRC

    return AsymmetricSelfPlayRC(
        space,
        make_env(config),
        make_env(config),
        policy_hidden=config.trpo.hidden,
        update_every=config.update_every,
        trpo_config=config.trpo,
        rng=rng,
        **baseline_settings(config, "asp-rc"),
    )


def _sagg_riac(config: Any, space: StartSpace, rng: np.random.Generator) -> Any:
    from startcurriculum.baselines.sagg_riac import SaggRiac

    return SaggRiac(
        space, update_every=config.update_every, rng=rng, **baseline_settings(config, "sagg-riac")
    )


#: curriculum name → factory (config, space, rng) → StartGenerator, for the baselines that
#: are not a PM model plus a selector (they build the tasks they walk or play in)
BASELINES: dict[str, Callable[[Any, StartSpace, np.random.Generator], Any]] = {
    "rc": _reverse_curriculum,
    "asp": _self_play,
    "asp-rc": _self_play_rc,
    "sagg-riac": _sagg_riac,
}


def make_performance(
    config: Any, space: StartSpace, value_fn: Any = None, env: Any = None
) -> PerformanceModel:
    """The PM model of a run; ``critic`` reads the learner's ``value_fn`` through ``env``."""
    if config.performance == "pmm":
        return PerformanceMap(
            space, goal_value=config.pmm_goal_value, unvisited=config.pmm_unvisited
        )
    if config.performance == "pmn":
        from startcurriculum.performance.network import StartValueNetwork

        return StartValueNetwork(space, hidden=config.trpo.hidden, fit_iters=config.pmn_fit_iters)
    if config.performance == "critic":
        from startcurriculum.performance.network import CriticPerformance

        observe = getattr(env, "observe", None)
        if observe is None:
            from startcurriculum.errors import UserError

            raise UserError(
                f"task {config.task!r} cannot probe its critic at a start (it has no observe()); "
                "use --performance pmn"
            )
        return CriticPerformance(space, value_fn, observe)
    # Its own stream for in-cell start offsets (continuous spaces), derived from the seed.
    rng = np.random.default_rng([config.seed, 2, 1])
    truth = GroundTruthMap(space, rollouts_per_cell=config.truth_rollouts, rng=rng)
    if config.performance == "truth":
        return truth
    return VisitedMap(truth)


def make_selector(config: Any) -> Selector:
    if config.curriculum == "ust":
        return Uniform()
    if config.curriculum == "gs":
        return GoodStarts(config.gs_low, config.gs_high)
    if config.curriculum == "spcrl":
        return SelfPaced()
    if config.curriculum == "tpg":
        return TemporalGain(config.tpg_temperature, config.tpg_positive_only)
    return SpatialGradient(config.sg_half_one_sided, delta=config.sg_delta)
