"""The key insertion (``key-insertion``): arm steps per second with the policy in the loop
next to Gymnasium's ``Pusher-v5`` one env at a time, the feasible starts' generation and cache
load, one curriculum update, and one TRPO iteration at the paper's batch.

``run(repeats)`` returns medians over ``repeats``:

- ``key_policy_steps_per_second``: 256 episodes from uniform feasible starts, each step one
  ``GaussianPolicy.act`` on all 256 observations (an untrained 3 × 64 policy, torch on one
  thread) and one ``KeyInsertion.step`` (one simulator step of 0.01); terminated episodes
  keep stepping. ``key_env_steps_per_second``: the same with actions drawn beforehand.
- ``pusher_v5_*``: ``gymnasium.make("Pusher-v5")`` stepped one env at a time with actions
  drawn beforehand (no policy: the ratio is conservative); one of its env steps is 5
  simulator steps (frame skip 5), so both its env steps and its simulator steps per second
  are given, and the ratio is taken on simulator steps (the same arm, the same timestep).
- ``starts_generation_time``: :func:`~startcurriculum.envs.key.key_starts.generate_starts` of the
  paper's 230 000 (once); ``starts_cache_load_time``: reading them back, checksum included.
- ``curriculum_update_time``: ``StartCurriculum.update`` with a (fresh) ``StartValueNetwork``
  on the 230 000 starts: 1000 proposals drawn, J at them, SG by central differences with
  Δ = 0.03 (14 probes each through the network, their feasibility from the set's probe table,
  as in training). The PMN's fit is not part of it (it happens in ``observe``).
  ``curriculum_update_time_cold``: the same on a set without the table, whose rows are
  probed as they are first proposed (every probe through the feasibility check: a run's
  first update, or a user's set without a store). ``probe_table_time``: the table of the
  230 000 starts' probes computed once (a run's first SG update, then cached on disk);
  ``probe_table_load_time``: reading it back, checksum included.
- ``key_iteration_time`` (``_rollout_time``, ``_update_time``; with ``iteration=True``):
  ``collect`` of at least 50,000 steps (T = 500, uniform starts, 64 parallel episodes) plus
  one ``TRPO.update`` with the paper's key settings (γ 0.998, max KL 5e-4, damping 5e-3),
  after one warm-up iteration.

Run it directly with ``PYTHONPATH=src python benchmarks/bench_key_insertion.py [--iteration]``;
``--only update [--repeats N]`` times only the curriculum update (:func:`run_update`, the
starts read from the cache of :func:`~startcurriculum.envs.key.key_starts.load_starts`, generated
once if absent), medians of ``N`` (default 15).
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

N_EPISODES = 256
STEPS_PER_REPEAT = 200
PUSHER_STEPS = 2000
PARALLEL_EPISODES = 64


def _stepping(task: Any, repeats: int) -> tuple[float, float]:
    import torch

    from benchutil import batched_rates
    from startcurriculum.rl import make_policy

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    starts = task.start_space.sample_uniform(N_EPISODES, rng)
    policy = make_policy(task)
    actions = rng.normal(0.0, 1.0, size=(STEPS_PER_REPEAT, N_EPISODES, 7))
    return batched_rates(task, policy, starts, actions, rng, repeats)


def _pusher(repeats: int) -> dict[str, Any]:
    import gymnasium as gym

    from benchutil import single_env_rate

    env = gym.make("Pusher-v5")
    frame_skip = int(env.unwrapped.frame_skip)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-2.0, 2.0, size=(PUSHER_STEPS, 7)).astype(np.float32)
    rate = single_env_rate(env, actions, repeats)
    env.close()
    return {
        "pusher_v5_env_steps_per_second": rate,
        "pusher_v5_frame_skip": frame_skip,
        "pusher_v5_simulator_steps_per_second": rate * frame_skip,
    }


def _probe_table(task: Any, store: Any, repeats: int) -> dict[str, float]:
    """The task's probe table at Δ = 0.03 computed (into ``store``) and loaded back."""
    t0 = time.perf_counter()
    task.start_space.probe_table(0.03)
    compute = time.perf_counter() - t0
    loads = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        assert store.load(0.03, task.start_space.states) is not None
        loads.append(time.perf_counter() - t0)
    return {"probe_table_time": compute, "probe_table_load_time": statistics.median(loads)}


def _update_times(states: np.ndarray, directory: Path, repeats: int) -> dict[str, float]:
    """The curriculum update with the probe table and without (cold), and the table's cost."""
    from startcurriculum.envs.key import key_starts
    from startcurriculum.envs.key.key_insertion import KeyInsertion

    initial = key_starts.initial_indices(states)
    cold = KeyInsertion(states, initial)
    _torch_seed()
    result = {"curriculum_update_time_cold": _curriculum_update(cold, repeats)}
    cold.close()
    store = key_starts.ProbeTableCache(states.shape[0], 0, directory)
    task = KeyInsertion(states, initial, probe_store=store)
    result.update(_probe_table(task, store, repeats))
    _torch_seed()
    result["curriculum_update_time"] = _curriculum_update(task, repeats)
    task.close()
    return result


def _torch_seed() -> None:
    import torch

    torch.manual_seed(0)


def _curriculum_update(task: Any, repeats: int) -> float:
    from startcurriculum.curriculum import StartCurriculum
    from startcurriculum.performance.network import StartValueNetwork
    from startcurriculum.selection import SpatialGradient

    space = task.start_space
    curriculum = StartCurriculum(
        space,
        StartValueNetwork(space),
        SpatialGradient(delta=0.03),
        update_every=2,
        proposals=1000,
        rng=np.random.default_rng(0),
    )
    times = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        curriculum.update()
        times.append(time.perf_counter() - t0)
    return statistics.median(times[1:])


def _iteration_times(task: Any) -> dict[str, float]:
    import torch

    from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    config = TRPOConfig(batch_size=50000, discount=0.998, max_kl=5e-4, damping=5e-3)
    policy = make_policy(task, hidden=config.hidden)
    trpo = TRPO(policy, ValueFunction(23, hidden=config.hidden), config)
    space = task.start_space
    rollouts, updates = [], []
    for _ in range(2):  # the first is a warm-up
        t0 = time.perf_counter()
        batch = collect(
            task, policy, lambda n: space.sample_uniform(n, rng), 50000, rng, PARALLEL_EPISODES
        )
        t1 = time.perf_counter()
        trpo.update(batch)
        rollouts.append(t1 - t0)
        updates.append(time.perf_counter() - t1)
    return {
        "key_iteration_time": rollouts[-1] + updates[-1],
        "key_iteration_rollout_time": rollouts[-1],
        "key_iteration_update_time": updates[-1],
    }


def run(repeats: int = 5, iteration: bool = False) -> dict[str, Any]:
    import torch

    from startcurriculum.envs.key import key_starts
    from startcurriculum.envs.key.key_insertion import KeyInsertion

    repeats = max(1, int(repeats))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory() as directory:
            count = key_starts.PAPER_STARTS
            t0 = time.perf_counter()
            states, parents = key_starts.generate_starts(count, 0)
            generation = time.perf_counter() - t0
            path = key_starts.cache_path(count, 0, Path(directory))
            key_starts.write_cached(path, states, parents, 0)
            loads = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                assert key_starts.read_cached(path, count, 0) is not None
                loads.append(time.perf_counter() - t0)
        task = KeyInsertion(states, key_starts.initial_indices(states))
        with_policy, env_only = _stepping(task, repeats)
        result: dict[str, Any] = {
            "key_policy_steps_per_second": with_policy,
            "key_env_steps_per_second": env_only,
            "key_episodes": N_EPISODES,
            **_pusher(repeats),
            "starts": count,
            "starts_generation_time": generation,
            "starts_cache_load_time": statistics.median(loads),
        }
        with tempfile.TemporaryDirectory() as directory:
            result.update(_update_times(states, Path(directory), repeats))
        if iteration:
            result.update(_iteration_times(task))
        task.close()
    finally:
        torch.set_num_threads(threads)
    result["ratio_policy_loop_to_pusher_simulator_steps"] = (
        with_policy / result["pusher_v5_simulator_steps_per_second"]
    )
    result["ratio_policy_loop_to_pusher_env_steps"] = (
        with_policy / result["pusher_v5_env_steps_per_second"]
    )
    result["target_ratio"] = 3.0
    result["target_starts_generation_time"] = 120.0
    result["target_starts_cache_load_time"] = 1.0
    result["target_curriculum_update_time"] = 0.05
    return result


def run_update(repeats: int = 15) -> dict[str, Any]:
    """Only the curriculum update's times (medians of ``repeats``) and the probe table's, on
    the cached starts (the table into a temporary directory)."""
    import torch

    from startcurriculum.envs.key import key_starts

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        states, _ = key_starts.load_starts(key_starts.PAPER_STARTS, 0)
        with tempfile.TemporaryDirectory() as directory:
            result = _update_times(states, Path(directory), max(1, int(repeats)))
    finally:
        torch.set_num_threads(threads)
    return {**result, "target_curriculum_update_time": 0.05}


def _option(args: list[str], name: str, default: str | None = None) -> str | None:
    return args[args.index(name) + 1] if name in args[:-1] else default


if __name__ == "__main__":
    arguments = sys.argv[1:]
    if _option(arguments, "--only") == "update":
        result = run_update(int(_option(arguments, "--repeats", "15")))
    else:
        result = run(3, iteration="--iteration" in arguments)
    print(json.dumps(result, indent=2))
