"""Time of one RC Brownian expansion (Florensa et al. 2017) on the paper's continuous maze.

``run(repeats)`` returns the median seconds of :meth:`ReverseCurriculum.expand` collecting
M = 1000 states with walks of T_B = 20 steps (so 50 walks stepped together, 1000 walk steps,
each preceded by the velocity reset of docs/paper-settings.md §9, the maze's
``walk_resets_state``) from 50 seed starts drawn from the space's initial starts, uniformly
inside the goal cell (25, 1). Target ≤ 50 ms (issue 4 §5).

Run it directly with ``PYTHONPATH=src python benchmarks/bench_reverse_curriculum.py``.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

import numpy as np

WALK_STATES = 1000
WALK_STEPS = 20
N_SEEDS = 50


def run(repeats: int = 10) -> dict[str, Any]:
    from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum
    from startcurriculum.envs import ContinuousMaze

    repeats = max(1, int(repeats))
    maze = ContinuousMaze()
    space = maze.start_space
    rc = ReverseCurriculum(
        space,
        ContinuousMaze(),
        walk_steps=WALK_STEPS,
        walk_states=WALK_STATES,
        rng=np.random.default_rng(0),
    )
    seeds = space.sample_initial(N_SEEDS, np.random.default_rng(1))
    rc.expand(seeds)  # warm-up: the walk env's buffers
    times = []
    for _ in range(repeats):
        before = rc.extra_steps
        t0 = time.perf_counter()
        states = rc.expand(seeds)
        times.append(time.perf_counter() - t0)
    assert states.shape == (WALK_STATES, 2)
    return {
        "rc_expansion_time": statistics.median(times),
        "rc_expansion_states": WALK_STATES,
        "rc_expansion_walk_steps": WALK_STEPS,
        "rc_expansion_env_steps": rc.extra_steps - before,
        "target_rc_expansion_time": 0.05,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
