"""What the critic's L-BFGS costs in one point-maze TRPO update (batch 20,000): the update's
time with ``critic_iters`` 25 (the paper's), 10, 5 and 1, median over three successive batches
after a first one, and the critic's loss after each fit.

    PYTHONPATH=src python benchmarks/point_critic_iters.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch

from startcurriculum.envs import make_task
from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction, collect, make_policy


def main() -> None:
    torch.set_num_threads(1)
    task = make_task("maze-point", {})
    space = task.start_space
    rng = np.random.default_rng(0)
    for iters in (25, 10, 5, 1):
        torch.manual_seed(0)
        config = TRPOConfig(batch_size=20_000, discount=0.998, critic_iters=iters)
        policy = make_policy(task)
        trpo = TRPO(policy, ValueFunction(12), config)
        times, losses = [], []
        for _ in range(4):
            batch = collect(task, policy, lambda n: space.sample_uniform(n, rng), 20_000, rng)
            start = time.perf_counter()
            stats = trpo.update(batch)
            times.append(time.perf_counter() - start)
            losses.append(round(stats["value_loss"], 4))
        print(f"critic_iters {iters}: update {statistics.median(times[1:]):.3f} s, loss {losses}")


if __name__ == "__main__":
    main()
