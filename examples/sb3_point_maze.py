"""SG with a PMM on a Gymnasium-Robotics PointMaze, trained by Stable-Baselines3 PPO.

The maze is Gymnasium-Robotics' medium maze with its goal fixed in one cell and a sparse
reward; success (within 0.45 of the goal) ends the episode. ``--uniform`` trains the same PPO
from uniform starts instead, for comparison. Every ``--eval-every`` steps the policy is
evaluated from a fixed set (every free cell × 2, deterministic actions); the curve goes to
``--out`` as CSV (steps, success).

    python examples/sb3_point_maze.py --steps 200000 --seed 0 --out runs/pm-sg.csv
    python examples/sb3_point_maze.py --steps 200000 --seed 0 --uniform --out runs/pm-ust.csv
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import gymnasium as gym
import gymnasium_robotics
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env

from startcurriculum import PerformanceMap, SpatialGradient, StartCurriculum, Uniform
from startcurriculum.integrations import CurriculumWrapper
from startcurriculum.integrations.robotics import maze_adapter
from startcurriculum.integrations.sb3 import CurriculumCallback

gym.register_envs(gymnasium_robotics)

# Gymnasium-Robotics' medium maze (1 wall, 0 free), the goal fixed at the far corner.
MAZE = [
    [1, 1, 1, 1, 1, 1, 1, 1],
    [1, 0, 0, 1, 1, 0, 0, 1],
    [1, 0, 0, 1, 0, 0, 0, 1],
    [1, 1, 0, 0, 0, 1, 1, 1],
    [1, 0, 0, 1, 0, 0, 0, 1],
    [1, 0, 1, 0, 0, 1, 0, 1],
    [1, 0, 0, 0, 1, 0, "g", 1],
    [1, 1, 1, 1, 1, 1, 1, 1],
]


def make_env() -> gym.Env:
    env = gym.make("PointMaze_Medium-v3", maze_map=MAZE, continuing_task=False)
    return CurriculumWrapper(env, **maze_adapter(env).kwargs)


class Evaluate(BaseCallback):
    """Success from a fixed set of starts every ``every`` steps, written to ``out``."""

    def __init__(self, every: int, out: Path | None):
        super().__init__()
        self.every, self.out, self.next = every, out, 0
        self.rows: list[tuple[int, float]] = []
        self.env = make_env()
        space = self.env.start_space
        self.starts = space.evaluation_starts(2, np.random.default_rng(0))

    def _evaluate(self) -> float:
        wins = 0
        for start in self.starts:
            obs, _ = self.env.reset(seed=0, options={"start": start})
            while True:
                action, _ = self.model.predict(obs, deterministic=True)
                obs, _, terminated, truncated, info = self.env.step(action)
                if terminated or truncated:
                    wins += bool(info["success"])
                    break
        return wins / len(self.starts)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            self.rows.append((self.num_timesteps, self._evaluate()))
            self.next += self.every
            if self.out is not None:
                self.out.parent.mkdir(parents=True, exist_ok=True)
                with self.out.open("w", newline="") as handle:
                    csv.writer(handle).writerows([("steps", "success"), *self.rows])
        return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--uniform", action="store_true", help="uniform starts (UST)")
    parser.add_argument(
        "--eval-every", type=int, default=20_000, help="steps between evaluations; 0: none"
    )
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)  # small networks: more threads only contend on a few cores
    space = make_env().start_space
    selector = Uniform() if args.uniform else SpatialGradient()
    curriculum = StartCurriculum(space, PerformanceMap(space), selector, update_every=2)
    envs = make_vec_env(make_env, n_envs=args.envs, seed=args.seed)
    model = PPO("MultiInputPolicy", envs, n_steps=256, seed=args.seed, verbose=0)
    driver = CurriculumCallback(curriculum)
    callbacks: list[BaseCallback] = [driver]
    if args.eval_every > 0:
        callbacks.append(Evaluate(args.eval_every, args.out))
    model.learn(args.steps, callback=CallbackList(callbacks))
    name = "UST" if args.uniform else "SG PMM"
    if args.eval_every > 0:
        evaluate = callbacks[-1]
        evaluate.rows.append((model.num_timesteps, evaluate._evaluate()))
        print(f"{name}: success {evaluate.rows[-1][1]:.3f} after {model.num_timesteps} steps "
              f"from {len(evaluate.starts)} fixed starts")  # fmt: skip
    else:
        print(f"{name}: {driver.updates} curriculum updates in {model.num_timesteps} steps")


if __name__ == "__main__":
    main()
