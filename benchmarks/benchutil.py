"""What several benchmarks measure the same way: batched and single-env step rates, and the
same measurement again on every core. Imported by the ``bench_*.py`` beside it."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym

    from startcurriculum.envs.base import VectorTask
    from startcurriculum.rl.policies import Policy


def batched_rates(
    task: VectorTask,
    policy: Policy,
    starts: np.ndarray,
    actions: np.ndarray,
    rng: np.random.Generator,
    repeats: int,
) -> tuple[float, float]:
    """Env steps per second (medians of ``repeats``) of a batched task from ``starts`` (n, d)
    for ``actions.shape[0]`` steps: each step one ``policy.act`` on all n observations and one
    ``task.step`` (the policy in the loop), then the same steps with ``actions`` (steps, n,
    a) drawn beforehand (the simulator alone). Episodes that end keep stepping."""
    n, steps = starts.shape[0], actions.shape[0]
    with_policy, env_only = [], []
    for _ in range(repeats):
        obs = task.reset(starts)
        t0 = time.perf_counter()
        for _ in range(steps):
            obs = task.step(policy.act(obs, rng)).obs
        with_policy.append(n * steps / (time.perf_counter() - t0))
        task.reset(starts)
        t0 = time.perf_counter()
        for action in actions:
            task.step(action)
        env_only.append(n * steps / (time.perf_counter() - t0))
    return statistics.median(with_policy), statistics.median(env_only)


def single_env_rate(env: gym.Env, actions: np.ndarray, repeats: int, seed: int = 0) -> float:
    """Steps per second (median of ``repeats``) of one Gymnasium env stepped one step at a
    time, the way its users run it, through ``actions`` (steps, a) drawn beforehand (no
    policy), reset where an episode ends (repeat k first resets with ``seed + k``)."""
    rates = []
    for repeat in range(repeats):
        env.reset(seed=seed + repeat)
        t0 = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        rates.append(actions.shape[0] / (time.perf_counter() - t0))
    return statistics.median(rates)


def on_all_cores(measure: Callable[[int], dict[str, float]]) -> dict[str, float]:
    """``measure(cores)`` with ``cores`` the cores this process may use, its keys suffixed
    ``_all_cores`` and ``cores`` added; empty on a one-core machine. ``measure`` gives a
    batched task's rollout pool that many threads and leaves torch on one, as ``train
    --threads`` does: torch's own threads, spinning between small operations, would take the
    cores from the pool's."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if not cores or cores < 2:
        return {}
    return {"cores": cores, **{f"{key}_all_cores": value for key, value in measure(cores).items()}}
