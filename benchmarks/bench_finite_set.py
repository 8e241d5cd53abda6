"""A 7-D finite start set (the key task's shape): one curriculum update with a network PM model
and SG over 1000 proposals — draw the proposals from 200,000 states, predict J there and at the
2·7 probes of each (15,000 network inputs), score and normalise. Target ≤ 50 ms (median).

Also, for scale, one PMN fit (25 L-BFGS iterations) on a batch of 50,000 states — the key
task's batch; the PMN is fit on every batch, not only at updates."""

from __future__ import annotations

import json
import statistics
import time

import numpy as np


def _setup(n_states: int = 200_000, dim: int = 7):
    import torch

    from startcurriculum import FiniteStartSet, SpatialGradient, StartCurriculum
    from startcurriculum.performance.network import StartValueNetwork

    torch.manual_seed(0)
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    states = rng.uniform(-1.0, 1.0, size=(n_states, dim))
    space = FiniteStartSet(
        states=states, initial=np.arange(10), low=np.full(dim, -1.5), high=np.full(dim, 1.5)
    )
    model = StartValueNetwork(space, hidden=(64, 64, 64), fit_iters=25)
    curriculum = StartCurriculum(
        space, model, SpatialGradient(delta=0.03), update_every=2, proposals=1000, rng=rng
    )
    return curriculum, space, model, rng


def _batch(space, rng, n: int):
    from startcurriculum import TrajectoryBatch

    episodes = n // 500
    states = space.states[rng.integers(space.size, size=n)]
    return TrajectoryBatch(
        states=states,
        episode=np.repeat(np.arange(episodes), 500),
        success=rng.random(episodes) < 0.3,
        lengths=np.full(episodes, 500),
        starts=states[::500].copy(),
    )


def run(repeats: int = 10) -> dict:
    curriculum, space, model, rng = _setup()
    model.observe(_batch(space, rng, 5_000))  # a fitted, non-constant network
    curriculum.update()  # warm-up (torch's first calls)
    update_times = []
    for _ in range(max(repeats, 5)):
        t0 = time.perf_counter()
        curriculum.update()
        update_times.append(time.perf_counter() - t0)
    batch = _batch(space, rng, 50_000)
    fit_times = []
    for _ in range(max(1, min(repeats, 3))):
        t0 = time.perf_counter()
        model.observe(batch)
        fit_times.append(time.perf_counter() - t0)
    return {
        "finite_set_states": space.size,
        "finite_set_dim": space.dim,
        "proposals": curriculum.proposals,
        "pmn_sg_update_seconds": statistics.median(update_times),
        "target_pmn_sg_update_seconds": 0.05,
        "pmn_fit_50k_states_seconds": statistics.median(fit_times),
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
