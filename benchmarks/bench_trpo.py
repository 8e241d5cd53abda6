"""Timing of the learner on the paper's discrete maze (30 × 20, 475 free cells, T = 100).

``run(repeats)`` returns medians in seconds of

- ``rollout_time``: ``collect`` of one batch of at least 3200 steps, starts uniform over free
  cells, 64 episodes in parallel;
- ``update_time``: one ``TRPO.update`` on that batch with the paper's settings;
- ``iteration_time``: the two together (median of the per-iteration sums);
- ``truth_map_time``: ``run_episodes`` of 10 starts on every free cell (4750 episodes), the
  ground-truth map of paper §5.1.
- ``continuous_*``: the same on the continuous maze (Gaussian policy, 12-D observations), and
  ``continuous_update_time_autograd_fisher`` for the update with ``TRPOConfig(fisher="autograd")``
  (Fisher products by differentiating the KL twice) and ``..._fixed_step_critic`` with
  ``TRPOConfig(critic_line_search=None)`` on the same iterations, for the ratios;

The policy trains while it is timed (each repeat is the next TRPO iteration), from an untrained
start, after a few untimed warm-up iterations. Torch runs on one thread, as in training.

Run it directly with ``PYTHONPATH=src python benchmarks/bench_trpo.py``.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import numpy as np
import torch

from startcurriculum.envs import ContinuousMaze, DiscreteMaze
from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy, run_episodes

WARMUP_ITERATIONS = 3


def run(repeats: int = 10, seed: int = 0) -> dict[str, Any]:
    """Median timings (seconds) of a TRPO iteration and of a ground-truth map rollout."""
    if repeats <= 0:
        raise ValueError(f"repeats must be positive, got {repeats}")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _measure(repeats, seed)
    finally:
        torch.set_num_threads(threads)


def _iterations(
    env: Any, repeats: int, seed: int, config: TRPOConfig | None = None
) -> tuple[list[float], list[float], list[int]]:
    """Rollout and update times of ``repeats`` TRPO iterations (after a warm-up)."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    config = config or TRPOConfig()
    space = env.start_space
    policy = make_policy(env, hidden=config.hidden)
    trpo = TRPO(policy, ValueFunction(env.observation_dim, hidden=config.hidden), config)
    rollout_times: list[float] = []
    update_times: list[float] = []
    steps: list[int] = []
    for i in range(WARMUP_ITERATIONS + repeats):
        t0 = time.perf_counter()
        batch = collect(env, policy, lambda n: space.sample_uniform(n, rng), config.batch_size, rng)
        t1 = time.perf_counter()
        trpo.update(batch)
        t2 = time.perf_counter()
        if i >= WARMUP_ITERATIONS:
            rollout_times.append(t1 - t0)
            update_times.append(t2 - t1)
            steps.append(batch.num_steps)
    return rollout_times, update_times, steps


def _measure(repeats: int, seed: int) -> dict[str, Any]:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    config = TRPOConfig()
    env = DiscreteMaze()
    space = env.start_space
    policy = make_policy(env, hidden=config.hidden)
    value_fn = ValueFunction(env.observation_dim, hidden=config.hidden)
    trpo = TRPO(policy, value_fn, config)

    def sample_starts(n: int) -> np.ndarray:
        return space.sample_uniform(n, rng)

    rollout_times: list[float] = []
    update_times: list[float] = []
    steps: list[int] = []
    for i in range(WARMUP_ITERATIONS + repeats):
        t0 = time.perf_counter()
        batch = collect(env, policy, sample_starts, config.batch_size, rng)
        t1 = time.perf_counter()
        trpo.update(batch)
        t2 = time.perf_counter()
        if i >= WARMUP_ITERATIONS:
            rollout_times.append(t1 - t0)
            update_times.append(t2 - t1)
            steps.append(batch.num_steps)

    starts = space.sample_in_cells(np.repeat(space.free_cells, 10), rng)
    truth_times: list[float] = []
    truth_steps = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        episodes = run_episodes(env, policy, starts, rng)
        truth_times.append(time.perf_counter() - t0)
        truth_steps = episodes.num_steps

    iteration = [a + b for a, b in zip(rollout_times, update_times, strict=True)]
    # The continuous maze: a Gaussian policy, 12-D observations, nothing repeats.
    c_rollout, c_update, c_steps = _iterations(ContinuousMaze(), repeats, seed)
    c_iteration = [a + b for a, b in zip(c_rollout, c_update, strict=True)]
    # Side by side: the same iterations with the Fisher products by double autograd.
    _, c_update_autograd, _ = _iterations(
        ContinuousMaze(), repeats, seed, TRPOConfig(fisher="autograd")
    )
    # ... and with the fixed-step L-BFGS critic of the 2018 code (fewer evaluations per fit).
    _, c_update_fixed, _ = _iterations(
        ContinuousMaze(), repeats, seed, TRPOConfig(critic_line_search=None)
    )
    return {
        "continuous_update_time_autograd_fisher": statistics.median(c_update_autograd),
        "continuous_update_time_fixed_step_critic": statistics.median(c_update_fixed),
        "continuous_rollout_time": statistics.median(c_rollout),
        "continuous_update_time": statistics.median(c_update),
        "continuous_iteration_time": statistics.median(c_iteration),
        "continuous_batch_steps": statistics.median(c_steps),
        "rollout_time": statistics.median(rollout_times),
        "update_time": statistics.median(update_times),
        "iteration_time": statistics.median(iteration),
        "truth_map_time": statistics.median(truth_times),
        "batch_steps": statistics.median(steps),
        "truth_map_episodes": int(starts.shape[0]),
        "truth_map_steps": int(truth_steps),
        "repeats": repeats,
        "torch_threads": 1,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
