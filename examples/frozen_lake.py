"""The whole API in one screen: SG on FrozenLake 8×8 with Stable-Baselines3 PPO.

FrozenLake is not ours: its start is set by writing the state index after a reset, s̄ is the
(column, row) of the agent's cell, and success is a reward of 1. Run it as

    python examples/frozen_lake.py [--steps 20000]
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from startcurriculum import GridStartSpace, PerformanceMap, SpatialGradient, StartCurriculum
from startcurriculum.integrations import CurriculumWrapper
from startcurriculum.integrations.sb3 import CurriculumCallback

MAP = gym.make("FrozenLake-v1", map_name="8x8").unwrapped.desc.astype(str)  # rows, top first
NROW, NCOL = MAP.shape
# S̄: the cells, x = column, y = row counted from the top (as FrozenLake numbers them);
# holes are no starts; the first starts are the two cells next to the goal.
free = (MAP != "H").T
space = GridStartSpace(free=free, goal=(NCOL - 1, NROW - 1), initial_cells=[[6, 7], [7, 6]])


def set_start(env: gym.Env, start: np.ndarray) -> int:
    col, row = (int(v) for v in start)
    env.unwrapped.s = row * NCOL + col
    return env.unwrapped.s


def to_start(env: gym.Env, obs: int) -> np.ndarray:
    return np.array([obs % NCOL, obs // NCOL], dtype=float)


def make_env() -> gym.Env:
    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=False, max_episode_steps=64)
    return CurriculumWrapper(
        env, space, set_start=set_start, to_start=to_start,
        success_key=lambda reward, terminated, info: reward > 0,
    )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)  # small networks: more threads only contend on a few cores
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=2)
    envs = make_vec_env(make_env, n_envs=4, seed=args.seed)
    model = PPO("MlpPolicy", envs, n_steps=128, batch_size=128, seed=args.seed, verbose=0)
    callback = CurriculumCallback(curriculum, seed=args.seed)
    model.learn(total_timesteps=args.steps, callback=callback)
    # success from every free cell, greedy policy
    wins = 0
    cells = space.free_cells
    for cell in cells:
        env = make_env()
        obs, _ = env.reset(seed=0, options={"start": space.cell_center(np.array([cell]))[0]})
        for _ in range(64):
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(int(action))
            if terminated or truncated:
                wins += reward > 0
                break
    print(
        f"{callback.updates} curriculum updates; start entropy "
        f"{curriculum.stats()['start_entropy']:.2f}; success from the {cells.size} free cells: "
        f"{wins / cells.size:.2f}"
    )


if __name__ == "__main__":
    main()
