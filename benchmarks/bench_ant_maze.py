"""The MuJoCo ant maze (``maze-ant``): env steps per second with the policy in the loop, one
TRPO iteration at the paper's batch, and Gymnasium-Robotics' ant maze side by side.

``run(repeats)`` returns medians over ``repeats``:

- ``ant_maze_policy_steps_per_second``: 256 episodes from uniform starts, each step one
  ``GaussianPolicy.act`` on all 256 observations (an untrained 3 × 64 policy, torch on one
  thread) and one ``AntMaze.step`` (RK4, the ant file's integrator); episodes that end keep
  stepping;
- ``ant_maze_env_steps_per_second``: the same steps with actions drawn beforehand (the
  simulator alone); ``ant_maze_euler_policy_steps_per_second``: the policy loop with the
  ``integrator="euler"`` option (other dynamics, for comparison only);
- ``gymnasium_robotics_*``: ``AntMaze_UMaze-v5`` (the same ant.xml, RK4, 5 substeps) stepped
  one env at a time with actions drawn beforehand (its simulator alone, no policy: the ratio
  is conservative), measured in the same run; absent with a reason when gymnasium-robotics is
  not installed;
- with ``iteration=True`` (slow: about a minute), ``ant_iteration_time``
  (``_rollout_time``, ``_update_time``): ``collect`` of at least 80,000 steps (T = 2000,
  uniform starts, ``PARALLEL_EPISODES`` slots) plus one ``TRPO.update`` with the paper's ant
  settings (γ 0.998, max KL 1e-2, damping 1e-3), one repeat after a warm-up;
- the ``..._all_cores`` figures: the RK4 policy loop (and, with ``iteration``, the iteration)
  again with the task's rollout pool on as many threads as this process has cores
  (``cores``) and torch still on one, as ``train --threads`` runs, and the policy loop's
  ratio to Gymnasium-Robotics' one env; absent on a one-core machine.

Run it directly with ``PYTHONPATH=src python benchmarks/bench_ant_maze.py [--iteration]``.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import numpy as np

N_EPISODES = 256
STEPS_PER_REPEAT = 40
PARALLEL_EPISODES = 64
GR_STEPS = 2000


def _policy_steps_per_second(
    repeats: int, integrator: str, threads: int = 1
) -> tuple[float, float]:
    import torch

    from benchutil import batched_rates
    from startcurriculum.envs.mujoco.ant_maze import AntMaze
    from startcurriculum.rl import make_policy

    torch.manual_seed(0)
    maze = AntMaze(integrator=integrator, threads=threads)
    rng = np.random.default_rng(0)
    starts = maze.start_space.sample_uniform(N_EPISODES, rng)
    policy = make_policy(maze)
    actions = rng.uniform(-1.0, 1.0, size=(STEPS_PER_REPEAT, N_EPISODES, 8))
    rates = batched_rates(maze, policy, starts, actions, rng, repeats)
    maze.close()
    return rates


def _iteration_times(threads: int = 1) -> dict[str, float]:
    import torch

    from startcurriculum.envs.mujoco.ant_maze import AntMaze
    from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    maze = AntMaze(threads=threads)
    config = TRPOConfig(batch_size=80000, discount=0.998, max_kl=1e-2, damping=1e-3)
    policy = make_policy(maze, hidden=config.hidden)
    trpo = TRPO(policy, ValueFunction(41, hidden=config.hidden), config)
    space = maze.start_space
    times = {}
    for _ in range(2):  # the first is a warm-up (the times kept are the second)
        t0 = time.perf_counter()
        batch = collect(
            maze, policy, lambda n: space.sample_uniform(n, rng), 80000, rng, PARALLEL_EPISODES
        )
        t1 = time.perf_counter()
        trpo.update(batch)
        t2 = time.perf_counter()
        times = {
            "ant_iteration_time": t2 - t0,
            "ant_iteration_rollout_time": t1 - t0,
            "ant_iteration_update_time": t2 - t1,
        }
    maze.close()
    return times


def _gymnasium_robotics(repeats: int) -> dict[str, Any]:
    try:
        import gymnasium as gym
        import gymnasium_robotics
    except ImportError as error:
        return {"gymnasium_robotics": f"not measured: {error}"}
    from benchutil import single_env_rate

    gym.register_envs(gymnasium_robotics)
    env = gym.make("AntMaze_UMaze-v5")
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(GR_STEPS, 8)).astype(np.float32)
    rate = single_env_rate(env, actions, repeats)
    env.close()
    return {
        "gymnasium_robotics_version": gymnasium_robotics.__version__,
        "gymnasium_robotics_ant_umaze_steps_per_second": rate,
    }


def run(repeats: int = 5, iteration: bool = False) -> dict[str, Any]:
    import torch

    from benchutil import on_all_cores

    repeats = max(1, int(repeats))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with_policy, env_only = _policy_steps_per_second(repeats, "rk4")
        euler, _ = _policy_steps_per_second(repeats, "euler")
        result: dict[str, Any] = {
            "ant_maze_policy_steps_per_second": with_policy,
            "ant_maze_env_steps_per_second": env_only,
            "ant_maze_euler_policy_steps_per_second": euler,
            "ant_maze_episodes": N_EPISODES,
            **_gymnasium_robotics(repeats),
        }
        if iteration:
            result.update(_iteration_times())

        def all_cores(cores: int) -> dict[str, float]:
            rates = {
                "ant_maze_policy_steps_per_second": _policy_steps_per_second(repeats, "rk4", cores)[
                    0
                ]
            }
            return {**rates, **(_iteration_times(cores) if iteration else {})}

        result.update(on_all_cores(all_cores))
    finally:
        torch.set_num_threads(threads)
    reference = result.get("gymnasium_robotics_ant_umaze_steps_per_second")
    if reference:
        result["ratio_policy_loop_to_gymnasium_robotics"] = with_policy / reference
        if "ant_maze_policy_steps_per_second_all_cores" in result:
            result["ratio_policy_loop_all_cores_to_gymnasium_robotics"] = (
                result["ant_maze_policy_steps_per_second_all_cores"] / reference
            )
    result["target_ant_maze_policy_steps_per_second"] = 5_000
    result["target_ratio_to_gymnasium_robotics"] = 1.7
    result["target_ant_iteration_time"] = 16.0
    return result


if __name__ == "__main__":
    print(json.dumps(run(iteration="--iteration" in sys.argv[1:]), indent=2))
