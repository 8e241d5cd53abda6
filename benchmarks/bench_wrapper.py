"""The curriculum's cost on someone else's environment and learner (Gymnasium-Robotics'
PointMaze_UMaze-v3, Stable-Baselines3 PPO), measured side by side with the same thing without
it, alternating, medians:

- ``wrapper_overhead``: (wrapped step time − bare step time) / bare step time, per env step
  over whole episodes (resets included: the wrapped reset draws a start and sets it); target
  ≤ 0.10;
- ``sb3_speed_ratio``: PPO ``learn`` steps/s on ``DummyVecEnv(8)`` with wrapper + callback
  (a curriculum with a PMM and uniform starts over every free cell, so that the episodes are
  those of the bare env) / without; target ≥ 0.90.

Needs gymnasium-robotics and stable-baselines3; reports ``skipped`` without them.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

MAZE = [[1, 1, 1, 1, 1], [1, 0, 0, "g", 1], [1, 1, 1, 0, 1], [1, 0, 0, 0, 1], [1, 1, 1, 1, 1]]


def _env(wrapped: bool):
    import gymnasium as gym

    from startcurriculum import StartDistribution
    from startcurriculum.integrations import CurriculumWrapper
    from startcurriculum.integrations.robotics import maze_adapter

    env = gym.make("PointMaze_UMaze-v3", maze_map=MAZE, continuing_task=False)
    adapter = maze_adapter(env)  # both: position noise off, the goal fixed
    if not wrapped:
        return env
    env = CurriculumWrapper(env, **adapter.kwargs)
    # Starts over every free cell, as the bare env resets: episodes of the same length.
    space = adapter.start_space
    p = space.free.ravel() / space.free.sum()
    env.set_start_distribution(StartDistribution("cells", p))
    return env


def _step_seconds(env, steps: int, seed: int) -> float:
    from benchutil import single_env_rate

    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 2)).astype(np.float32)
    return 1.0 / single_env_rate(env, actions, 1, seed=seed)


def everywhere_curriculum(space, update_every: int = 2):
    """UST over every free cell of ``space`` from the first rollout on, as the bare env resets:
    the same episodes with and without the curriculum, so that a ratio is the machinery's cost
    (SG's first starts at the goal make short episodes and more resets, a different workload)."""
    from startcurriculum import BoxStartSpace, PerformanceMap, StartCurriculum, Uniform

    everywhere = BoxStartSpace(
        space.low,
        space.high,
        space.feasible,
        cell_size=space.sizes,
        goal=space.goal_state,
        initial_cells=np.argwhere(space.free),
    )
    return StartCurriculum(
        everywhere, PerformanceMap(everywhere), Uniform(), update_every=update_every
    )


def _learn_steps_per_second(curriculum: bool, steps: int) -> float:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from startcurriculum.integrations.sb3 import CurriculumCallback

    torch.set_num_threads(1)
    envs = make_vec_env(lambda: _env(curriculum), n_envs=8, seed=0)
    model = PPO("MultiInputPolicy", envs, n_steps=128, batch_size=256, n_epochs=2, seed=0)
    callback = None
    if curriculum:
        callback = CurriculumCallback(everywhere_curriculum(envs.get_attr("start_space")[0]))
    start = time.perf_counter()
    model.learn(steps, callback=callback)
    return model.num_timesteps / (time.perf_counter() - start)


def run(repeats: int = 10) -> dict:
    try:
        import gymnasium as gym
        import gymnasium_robotics
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        return {"skipped": f"needs gymnasium-robotics and stable-baselines3 ({exc})"}
    gym.register_envs(gymnasium_robotics)
    bare_env, wrapped_env = _env(False), _env(True)
    bare, wrapped = [], []
    for k in range(max(repeats, 3)):
        bare.append(_step_seconds(bare_env, 6000, k))
        wrapped.append(_step_seconds(wrapped_env, 6000, k))
    plain, curriculum = [], []
    for _ in range(max(1, min(repeats, 3))):
        plain.append(_learn_steps_per_second(False, 8 * 128 * 4))
        curriculum.append(_learn_steps_per_second(True, 8 * 128 * 4))
    bare_s, wrapped_s = statistics.median(bare), statistics.median(wrapped)
    return {
        "point_maze_step_seconds": bare_s,
        "wrapped_step_seconds": wrapped_s,
        "wrapper_overhead": (wrapped_s - bare_s) / bare_s,
        "target_wrapper_overhead": 0.10,
        "sb3_ppo_steps_per_second": statistics.median(plain),
        "sb3_ppo_curriculum_steps_per_second": statistics.median(curriculum),
        "sb3_speed_ratio": statistics.median(curriculum) / statistics.median(plain),
        "target_sb3_speed_ratio": 0.90,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
