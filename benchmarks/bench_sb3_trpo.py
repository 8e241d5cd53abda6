"""Our TRPO iteration on the discrete maze against sb3-contrib's TRPO on the same maze, side by
side in one process, alternating rounds, torch on one thread for both.

Both learn from uniform starts over the free cells with the paper's learner where sb3-contrib
has the setting: a batch of 3,200 steps, three hidden layers of 64 with ReLU for the policy and
for the critic, γ = 1, GAE λ = 0.95, at most 10 conjugate-gradient steps with damping 5e-3, a
KL bound of 5e-4, normalised advantages. What each library does its own way stays its own:
ours collects 64 episodes at a time (one batched policy call and one batched maze step per
time step) and fits the critic by full-batch L-BFGS (25 iterations); sb3-contrib steps one
Gymnasium env (``startcurriculum/DiscreteMaze-v0``, the same maze and horizon) through a
``DummyVecEnv`` and fits the critic by Adam on minibatches (its defaults: 10 epochs of 128).

- ``ours_iteration_time``, ``sb3_contrib_iteration_time``: seconds per iteration (rollout and
  update), medians over every timed iteration of every round;
- ``sb3_contrib_ratio``: theirs / ours from those medians (target ≥ 14, docs/benchmarks.md).

Needs the ``sb3`` extra; reports ``skipped`` without sb3-contrib.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import numpy as np

BATCH = 3200
WARMUP = 2


def _ours(iterations: int, seed: int) -> list[float]:
    import torch

    from startcurriculum.envs import DiscreteMaze
    from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = DiscreteMaze()
    config = TRPOConfig(batch_size=BATCH)
    policy = make_policy(env, hidden=config.hidden)
    trpo = TRPO(policy, ValueFunction(env.observation_dim, hidden=config.hidden), config)
    space = env.start_space
    times = []
    for _ in range(WARMUP + iterations):
        start = time.perf_counter()
        batch = collect(env, policy, lambda n: space.sample_uniform(n, rng), BATCH, rng)
        trpo.update(batch)
        times.append(time.perf_counter() - start)
    return times[WARMUP:]


def _theirs(iterations: int, seed: int) -> list[float]:
    import gymnasium as gym
    import torch
    from sb3_contrib import TRPO
    from stable_baselines3.common.callbacks import BaseCallback

    import startcurriculum  # noqa: F401  (registers the Gymnasium ids)

    class Stamps(BaseCallback):
        """The wall clock at the start of every rollout: an iteration is the gap."""

        def __init__(self) -> None:
            super().__init__()
            self.stamps: list[float] = []

        def _on_rollout_start(self) -> None:
            self.stamps.append(time.perf_counter())

        def _on_step(self) -> bool:
            return True

    model = TRPO(
        "MlpPolicy",
        gym.make("startcurriculum/DiscreteMaze-v0"),
        n_steps=BATCH,
        gamma=1.0,
        gae_lambda=0.95,
        cg_max_steps=10,
        cg_damping=5e-3,
        target_kl=5e-4,
        normalize_advantage=True,
        policy_kwargs={
            "net_arch": {"pi": [64, 64, 64], "vf": [64, 64, 64]},
            "activation_fn": torch.nn.ReLU,
        },
        seed=seed,
        device="cpu",
    )
    stamps = Stamps()
    # one rollout more than timed: the last gap ends where the last timed update does
    model.learn(total_timesteps=BATCH * (WARMUP + iterations + 1), callback=stamps)
    gaps = np.diff(stamps.stamps)
    return [float(g) for g in gaps[WARMUP : WARMUP + iterations]]


def run(repeats: int = 10, rounds: int = 2) -> dict[str, Any]:
    try:
        import sb3_contrib  # noqa: F401
    except ImportError as error:
        return {"skipped": f"sb3-contrib is not installed ({error}); pip install -e '.[sb3]'"}
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        per_round = max(2, repeats // rounds)
        ours: list[float] = []
        theirs: list[float] = []
        for k in range(rounds):
            ours += _ours(per_round, seed=k)
            theirs += _theirs(per_round, seed=k)
    finally:
        torch.set_num_threads(threads)
    mine, other = statistics.median(ours), statistics.median(theirs)
    return {
        "ours_iteration_time": mine,
        "sb3_contrib_iteration_time": other,
        "sb3_contrib_ratio": other / mine,
        "iterations_timed_each": len(ours),
        "target_sb3_contrib_ratio": 14.0,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
