"""End-to-end ``train`` at its defaults (SG + PMM on the paper's maze, batch 3200, evaluation on
every free cell × 5 every 5 iterations, map snapshots and checkpoints included): seconds per
iteration. Also the ground-truth variant's cost (SG + truth), and the core curriculum update
(PMM refit + SG distribution) alone."""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def _train_seconds_per_iteration(iterations: int, performance: str) -> float:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.train import train

    with tempfile.TemporaryDirectory() as tmp:
        config = TrainConfig(performance=performance, iterations=iterations, seed=0)
        start = time.perf_counter()
        train(config, Path(tmp) / "run")
        return (time.perf_counter() - start) / iterations


def _curriculum_update_seconds(repeats: int) -> float:
    from startcurriculum import PerformanceMap, SpatialGradient, StartCurriculum
    from startcurriculum.envs import DiscreteMaze
    from startcurriculum.types import TrajectoryBatch

    space = DiscreteMaze().start_space
    rng = np.random.default_rng(0)
    n = 5 * 3200  # l = 5 iterations of 3200 states
    states = space.sample_uniform(n, rng)
    batch = TrajectoryBatch(
        states=states,
        episode=np.arange(n) // 100,
        success=rng.random(n // 100) < 0.3,
        lengths=np.full(n // 100, 100),
        starts=states[::100],
    )
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=1)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        curriculum.observe(batch)
        curriculum.sample(64, rng)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(repeats: int = 10) -> dict:
    iterations = 50
    runs = max(1, min(repeats, 3))
    sg_pmm = [_train_seconds_per_iteration(iterations, "pmm") for _ in range(runs)]
    sg_truth = [_train_seconds_per_iteration(iterations, "truth") for _ in range(runs)]
    return {
        "train_sg_pmm_seconds_per_iteration": statistics.median(sg_pmm),
        "train_sg_truth_seconds_per_iteration": statistics.median(sg_truth),
        "train_runs": runs,
        "train_iterations_per_run": iterations,
        "curriculum_update_time": _curriculum_update_seconds(max(repeats, 5)),
        "target_train_seconds_per_iteration": 0.2,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
