"""How much of a batch's physics ``collect`` spends on episodes beyond the batch: the rows it
steps (every running episode at every step) against the steps it keeps (the shortest
start-order prefix of episodes reaching the batch size), for an untrained 3 × 64 policy from
uniform starts, three batches.

    PYTHONPATH=src python benchmarks/collect_waste.py maze-point 20000
    PYTHONPATH=src python benchmarks/collect_waste.py key-insertion 50000
    PYTHONPATH=src python benchmarks/collect_waste.py maze-ant 80000 1
"""

from __future__ import annotations

import sys

import numpy as np


def main(task_name: str, batch_size: int, batches: int = 3) -> None:
    import torch

    import startcurriculum.rl.rollout as rollout
    from startcurriculum.envs.registry import make_task
    from startcurriculum.rl import make_policy

    torch.set_num_threads(1)
    stepped = [0]
    step = rollout._Stepper.step

    def counting(self, rows, actions):  # type: ignore[no-untyped-def]
        stepped[0] += rows.shape[0]
        return step(self, rows, actions)

    rollout._Stepper.step = counting  # type: ignore[method-assign]
    task = make_task(task_name)
    policy = make_policy(task, hidden=(64, 64, 64))
    rng = np.random.default_rng(0)
    space = task.start_space
    for _ in range(batches):
        stepped[0] = 0
        batch = rollout.collect(
            task, policy, lambda n: space.sample_uniform(n, rng), batch_size, rng
        )
        waste = 1 - batch.num_steps / stepped[0]
        print(
            f"{task_name}: kept {batch.num_steps} steps of {batch.num_episodes} episodes, "
            f"stepped {stepped[0]} rows: {waste:.1%} beyond the batch"
        )


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), *(int(a) for a in sys.argv[3:4]))
