"""Every random stream of a run, in one place: each derived from the run's seed and a stream
number, so that one never perturbs another and none needs a checkpoint beyond the training
generator.

| stream | keys | what draws from it |
|---|---|---|
| training (the seed alone) | — | starts, actions of the training batches (checkpointed) |
| ``EVALUATION`` | iteration | evaluation episodes; ``(iteration, 1)`` the paper's starts; |
| | | ``0`` the grid protocol's fixed set |
| ``TRUTH_ROLLOUTS`` | update | the ground-truth map's rollouts |
| ``GENERATOR`` | — | the start generator's own draws (proposals, RC's walks, ...; checkpointed) |
| ``SNAPSHOT`` | iteration | starts drawn to picture a baseline's distribution |
| ``TASK`` | 0 learner, 1 evaluation | a task's own reset noise (the ant) |
| ``PER_START`` | iteration, seed | ``startcurriculum evaluate``, after training |
| ``TRUTH_CELLS`` | — | the ground-truth map's in-cell start offsets (continuous spaces) |

``TRUTH_CELLS`` was ``[seed, 2, 1]`` before, the same stream as the truth rollouts of update 1;
the map draws from it only on continuous spaces, where no committed run used a ground-truth map.
"""

from __future__ import annotations

import numpy as np

EVALUATION, TRUTH_ROLLOUTS, GENERATOR, SNAPSHOT, TASK, PER_START, TRUTH_CELLS = 1, 2, 3, 4, 5, 6, 7


def training(seed: int) -> np.random.Generator:
    """The run's training generator (checkpointed with the run)."""
    return np.random.default_rng(seed)


def stream(seed: int, kind: int, *keys: int) -> np.random.Generator:
    """The generator of stream ``kind`` of the run of ``seed``, keyed by ``keys``."""
    return np.random.default_rng([seed, kind, *keys])


def seed_key(seed: int, kind: int, *keys: int) -> list[int]:
    """The seed list of a stream, for tasks seeded with one (``task.seed(key)``)."""
    return [seed, kind, *keys]
