"""The MuJoCo point maze (``maze-point``): env steps per second with the policy in the loop, a
TRPO iteration at the paper's batch, and Gymnasium-Robotics' point maze side by side.

``run(repeats)`` returns medians over ``repeats``:

- ``point_maze_policy_steps_per_second``: 256 episodes from uniform starts, each step one
  ``GaussianPolicy.act`` on all 256 observations (an untrained 3 × 64 policy, torch on one
  thread) and one ``PointMaze.step``; episodes that reach the goal keep stepping;
- ``point_maze_env_steps_per_second``: the same steps with actions drawn beforehand (the
  simulator alone);
- ``point_iteration_time`` (``_rollout_time``, ``_update_time``): ``collect`` of at least
  20,000 steps (T = 500, uniform starts, ``PARALLEL_EPISODES`` slots) plus one
  ``TRPO.update`` with the paper's point settings (γ 0.998, max KL 5e-4, damping 5e-3);
- ``gymnasium_robotics_*``: ``PointMaze_UMaze-v3`` stepped one env at a time with actions
  drawn beforehand (its simulator alone, no policy: the ratio is conservative), measured in the
  same run; absent with a reason when gymnasium-robotics is not installed;
- the ``..._all_cores`` figures: the policy loop and the iteration again with the task's
  rollout pool on as many threads as this process has cores (``cores``) and torch still on
  one, as ``train --threads`` runs, and the policy loop's ratio to Gymnasium-Robotics' one
  env; absent on a one-core machine.

Run it directly with ``PYTHONPATH=src python benchmarks/bench_point_maze.py``.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import numpy as np

N_EPISODES = 256
STEPS_PER_REPEAT = 200
PARALLEL_EPISODES = 64
GR_STEPS = 5000


def _policy_steps_per_second(repeats: int, threads: int = 1) -> tuple[float, float]:
    import torch

    from benchutil import batched_rates
    from startcurriculum.envs.mujoco.point_maze import PointMaze
    from startcurriculum.rl import make_policy

    torch.manual_seed(0)
    maze = PointMaze(threads=threads)
    rng = np.random.default_rng(0)
    starts = maze.start_space.sample_uniform(N_EPISODES, rng)
    actions = rng.normal(0.0, 1.0, size=(STEPS_PER_REPEAT, N_EPISODES, 2))
    rates = batched_rates(maze, make_policy(maze), starts, actions, rng, repeats)
    maze.close()
    return rates


def _iteration_times(repeats: int, threads: int = 1) -> dict[str, float]:
    import torch

    from startcurriculum.envs.mujoco.point_maze import PointMaze
    from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    maze = PointMaze(threads=threads)
    config = TRPOConfig(batch_size=20000, discount=0.998, max_kl=5e-4, damping=5e-3)
    policy = make_policy(maze, hidden=config.hidden)
    trpo = TRPO(policy, ValueFunction(12, hidden=config.hidden), config)
    space = maze.start_space
    rollouts, updates = [], []
    for i in range(1 + repeats):
        t0 = time.perf_counter()
        batch = collect(
            maze, policy, lambda n: space.sample_uniform(n, rng), 20000, rng, PARALLEL_EPISODES
        )
        t1 = time.perf_counter()
        trpo.update(batch)
        t2 = time.perf_counter()
        if i:  # the first is a warm-up
            rollouts.append(t1 - t0)
            updates.append(t2 - t1)
    maze.close()
    total = [a + b for a, b in zip(rollouts, updates, strict=True)]
    return {
        "point_iteration_time": statistics.median(total),
        "point_iteration_rollout_time": statistics.median(rollouts),
        "point_iteration_update_time": statistics.median(updates),
    }


def _gymnasium_robotics(repeats: int) -> dict[str, Any]:
    try:
        import gymnasium as gym
        import gymnasium_robotics
    except ImportError as error:
        return {"gymnasium_robotics": f"not measured: {error}"}
    from benchutil import single_env_rate

    gym.register_envs(gymnasium_robotics)
    env = gym.make("PointMaze_UMaze-v3")
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(GR_STEPS, 2)).astype(np.float32)
    rate = single_env_rate(env, actions, repeats)
    env.close()
    return {
        "gymnasium_robotics_version": gymnasium_robotics.__version__,
        "gymnasium_robotics_point_umaze_steps_per_second": rate,
    }


def run(repeats: int = 5) -> dict[str, Any]:
    import torch

    from benchutil import on_all_cores

    repeats = max(1, int(repeats))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with_policy, env_only = _policy_steps_per_second(repeats)
        result: dict[str, Any] = {
            "point_maze_policy_steps_per_second": with_policy,
            "point_maze_env_steps_per_second": env_only,
            "point_maze_episodes": N_EPISODES,
            **_iteration_times(repeats),
            **_gymnasium_robotics(repeats),
        }
        result.update(
            on_all_cores(
                lambda cores: {
                    "point_maze_policy_steps_per_second": _policy_steps_per_second(repeats, cores)[
                        0
                    ],
                    **_iteration_times(repeats, cores),
                }
            )
        )
    finally:
        torch.set_num_threads(threads)
    reference = result.get("gymnasium_robotics_point_umaze_steps_per_second")
    if reference:
        result["ratio_policy_loop_to_gymnasium_robotics"] = with_policy / reference
        if "point_maze_policy_steps_per_second_all_cores" in result:
            result["ratio_policy_loop_all_cores_to_gymnasium_robotics"] = (
                result["point_maze_policy_steps_per_second_all_cores"] / reference
            )
    result["target_point_maze_policy_steps_per_second"] = 150_000
    result["target_point_iteration_time"] = 0.5
    return result


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
