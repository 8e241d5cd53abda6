"""Continuous-maze environment steps per second, batched: 1024 episodes stepped together with
random actions (standard normal, like a fresh Gaussian policy's raw output, so some exceed
[-1, 1] and are clipped), symmetric and asymmetric dynamics. Actions are generated before the
clock starts; episodes that reach the goal keep stepping (only the environment is timed).
Target ≥ 1,000,000 steps/s; the released implementation steps 2,400–3,500 per second."""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

N_EPISODES = 1024
STEPS_PER_REPEAT = 200


def _steps_per_second(asymmetric: bool, repeats: int) -> float:
    from startcurriculum.envs import ContinuousMaze

    maze = ContinuousMaze(asymmetric=asymmetric)
    rng = np.random.default_rng(0)
    starts = maze.start_space.sample_uniform(N_EPISODES, rng)
    actions = rng.standard_normal((STEPS_PER_REPEAT, N_EPISODES, 2)).astype(np.float32)
    maze.reset(starts)
    for action in actions[:10]:  # warm-up: buffers, caches
        maze.step(action)
    rates = []
    for _ in range(repeats):
        maze.reset(starts)
        t0 = time.perf_counter()
        for action in actions:
            maze.step(action)
        rates.append(N_EPISODES * STEPS_PER_REPEAT / (time.perf_counter() - t0))
    return statistics.median(rates)


def run(repeats: int = 10) -> dict:
    repeats = max(1, int(repeats))
    return {
        "continuous_maze_steps_per_second": _steps_per_second(False, repeats),
        "continuous_maze_asymmetric_steps_per_second": _steps_per_second(True, repeats),
        "continuous_maze_episodes": N_EPISODES,
        "continuous_maze_steps_per_repeat": STEPS_PER_REPEAT,
        "target_continuous_maze_steps_per_second": 1_000_000,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
