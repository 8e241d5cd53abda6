"""Resident memory over a long run: is it flat once training has warmed up?

    python benchmarks/rss_flatness.py --iterations 1000 --curriculum sg --performance pmm

Trains one run in this process (the paper's discrete maze by default) and reads the resident
set size from /proc/self/statm after every metrics row. Prints RSS every ``--every`` rows, then
the RSS after warm-up (the row at 10 % of the run), at the end, and the least-squares slope
over the second half in KiB per 100 iterations. Numbers only: a report, not a test.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.train import Trainer, train
from startcurriculum.rl.config import TRPOConfig

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_kib() -> float:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * PAGE / 1024


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=1000)
    parser.add_argument("--curriculum", default="sg")
    parser.add_argument("--performance", default="pmm")
    parser.add_argument("--task", default="maze-discrete")
    parser.add_argument("--batch-size", type=int, default=None, help="default: TRPOConfig's")
    parser.add_argument("--every", type=int, default=20, help="print every this many rows")
    args = parser.parse_args(argv)
    trpo = TRPOConfig() if args.batch_size is None else TRPOConfig(batch_size=args.batch_size)
    config = TrainConfig(
        task=args.task,
        curriculum=args.curriculum,
        performance=args.performance,
        iterations=args.iterations,
        trpo=trpo,
    )
    samples: list[tuple[int, float]] = []
    original = Trainer._checkpoint_point

    def measured(self: Trainer, start_wall: float) -> float:
        result = original(self, start_wall)
        samples.append((self.iteration, rss_kib()))
        if len(samples) % args.every == 0:
            mib = samples[-1][1] / 1024
            print(f"iteration {self.iteration:6d}: RSS {mib:8.1f} MiB", flush=True)
        return result

    Trainer._checkpoint_point = measured  # type: ignore[method-assign]
    with tempfile.TemporaryDirectory() as directory:
        train(config, Path(directory) / "run")
    iterations = np.array([i for i, _ in samples], dtype=float)
    rss = np.array([r for _, r in samples])
    warm = int(len(samples) * 0.1)
    half = len(samples) // 2
    slope = np.polyfit(iterations[half:], rss[half:], 1)[0] * 100 if len(samples) > 4 else 0.0
    print(
        f"{args.task} {args.curriculum}/{args.performance}, {args.iterations} iterations: "
        f"RSS {rss[warm] / 1024:.1f} MiB at iteration {int(iterations[warm])}, "
        f"{rss[-1] / 1024:.1f} MiB at the end, max {rss.max() / 1024:.1f} MiB; "
        f"second-half slope {slope:+.1f} KiB per 100 iterations"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
