"""Does the point maze's simulator step release the GIL? The question behind a pipelined
``collect`` (one group of episodes on the simulator while the policy runs for the other).

Times ``BatchedRollout.advance`` 200 times on 256 episodes (the pool off: it runs on the
calling thread), a stand-in for the policy's work that itself releases the GIL (matrix
products in numpy on one BLAS thread), and both at once in two threads. If the simulator
released the GIL for its work, both would take about the longer of the two; if it held it,
their sum. (A pure-Python competitor would measure Python's 5 ms GIL switch interval
instead.) Run with nothing else on the cores::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 PYTHONPATH=src python benchmarks/point_gil_overlap.py
"""

from __future__ import annotations

import threading
import time

import numpy as np

from startcurriculum.envs import make_task


def main(repeats: int = 2) -> None:
    task = make_task("maze-point", {"threads": 1})
    task.reset(task.start_space.sample_uniform(256, np.random.default_rng(0)))
    sim = task._sim

    def physics() -> None:
        for _ in range(200):
            sim.advance()

    matrix = np.random.default_rng(1).standard_normal((400, 400))

    def policy_work() -> None:
        for _ in range(150):
            matrix @ matrix

    for _ in range(repeats):
        start = time.perf_counter()
        physics()
        alone = time.perf_counter() - start
        start = time.perf_counter()
        policy_work()
        busy = time.perf_counter() - start
        thread = threading.Thread(target=physics)
        start = time.perf_counter()
        thread.start()
        policy_work()
        thread.join()
        both = time.perf_counter() - start
        print(
            f"physics {alone:.3f} s, numpy {busy:.3f} s, both in two threads {both:.3f} s "
            f"(their sum {alone + busy:.3f} s, the longer {max(alone, busy):.3f} s)"
        )


if __name__ == "__main__":
    main()
