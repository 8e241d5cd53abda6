"""One update of each start generator that reads episodes itself (the baselines registry's
methods after the paper, and SAGG-RIAC beside them): ``observe`` of one iteration's batch at an
update iteration (l = 1), after a few warm-up iterations have filled its buffers and history.
Two shapes: the paper's 528-cell point G-maze map size (a 56 × 56 grid with 528 free cells,
continuous) and a 200,000-state finite set in 7-D (the key task's shape). Each batch is the
paper's 64 episodes of 50 steps, started where the generator's ``sample`` says. Targets:
≤ 10 ms on the map, ≤ 50 ms on the finite set (medians; the means and maxima are reported too,
since ALP-GMM's fits come every 250 episodes, not at every update)."""

from __future__ import annotations

import statistics
import time

import numpy as np

EPISODES, STEPS = 64, 50
NAMES = ("sagg-riac", "alp-gmm", "demo-reverse", "plr", "vds")


def _batch(generator, rng: np.random.Generator, with_advantages: bool):
    from startcurriculum.types import TrajectoryBatch

    starts = generator.sample(EPISODES, rng)
    states = np.repeat(starts, STEPS, axis=0)  # episodes that stay at their start
    n = states.shape[0]
    return TrajectoryBatch(
        states=states,
        episode=np.repeat(np.arange(EPISODES), STEPS),
        success=rng.random(EPISODES) < 0.4,
        lengths=np.full(EPISODES, STEPS),
        starts=starts,
        advantages=rng.normal(size=n) if with_advantages else None,
    )


def _spaces():
    from startcurriculum.spaces import FiniteStartSet, GridStartSpace

    rng = np.random.default_rng(0)
    free = np.zeros((56, 56), bool)
    free.ravel()[rng.choice(free.size, 527, replace=False)] = True
    free[55, 55] = True  # the goal's cell
    grid = GridStartSpace(free=free, goal=(55, 55), continuous=True)
    states = rng.uniform(-1.0, 1.0, size=(200_000, 7))
    finite = FiniteStartSet(
        states, initial=states[:10], goal=np.zeros(7), low=-np.ones(7), high=np.ones(7)
    )
    return {"map_528": grid, "finite_200k_x7": finite}


def _generator(name: str, space):
    from startcurriculum.baselines import (
        AlpGmm,
        DemoReverse,
        PrioritizedReplay,
        SaggRiac,
        ValueDisagreement,
    )

    rng = np.random.default_rng(1)
    if name == "sagg-riac":
        return SaggRiac(space, update_every=1, rng=rng)
    if name == "alp-gmm":
        return AlpGmm(space, update_every=1, rng=rng)
    if name == "plr":
        return PrioritizedReplay(space, update_every=1)
    if name == "vds":  # the members' fits included: they run after every iteration
        return ValueDisagreement(space, update_every=1, rng=rng)
    demo = None if space.cells is not None else space.states[:100]
    return DemoReverse(space, demo, update_every=1)


def run(repeats: int = 10) -> dict:
    out: dict[str, float] = {}
    for shape, space in _spaces().items():
        for name in NAMES:
            generator = _generator(name, space)
            generator.begin()
            rng = np.random.default_rng(2)
            for _ in range(5):  # warm-up: buffers, history, regions
                generator.observe(_batch(generator, rng, name == "plr"))
            times = []
            for _ in range(max(repeats, 8)):
                batch = _batch(generator, rng, name == "plr")
                t0 = time.perf_counter()
                generator.observe(batch)
                times.append(time.perf_counter() - t0)
            key = f"{name.replace('-', '_')}_{shape}"
            out[f"{key}_ms"] = round(1000 * statistics.median(times), 3)
            # ALP-GMM refits every 250 episodes (about every 4th update here): the mean is the
            # cost per update, the max one update with a fit
            out[f"{key}_mean_ms"] = round(1000 * statistics.fmean(times), 3)
            out[f"{key}_max_ms"] = round(1000 * max(times), 3)
    out["target_map_ms"] = 10.0
    out["target_finite_set_ms"] = 50.0
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2))
