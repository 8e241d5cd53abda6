"""The squared-error fits by L-BFGS (TRPO's critic, the PMN) over a whole MuJoCo-sized batch in
one pass against slices of :data:`~startcurriculum.rl.fitting.ROWS_PER_SLICE` rows, side by
side in alternating rounds (``startcurriculum.rl.fitting``'s docstring says why slices help).

``run(repeats)`` returns, per batch shape (rows × inputs of each task's fit), the median
seconds of one fit of 25 L-BFGS iterations with the strong-Wolfe line search from the same
initial weights on the same data, ``<fit>_one_pass_time`` and ``<fit>_sliced_time``, and
their ratio ``<fit>_speedup``:

- ``point_critic``: 20,000 × 12 (the point maze's batch and observation);
- ``key_critic``: 50,000 × 23 and ``key_pmn``: 50,000 × 7 (the key insertion's batch, its
  observation and its 7-D start space);
- ``ant_critic``: 80,000 × 41 (the ant's batch and observation).

Inputs are uniform in [-1, 1], targets 0/1 with 30 % ones (a goal-reaching outcome); the
64-64-64 networks are the paper's. Torch on one thread, as in training.

    PYTHONPATH=src python benchmarks/bench_sliced_fit.py [REPEATS]
"""

from __future__ import annotations

import copy
import json
import statistics
import sys
import time
from typing import Any

import torch

from startcurriculum.rl.fitting import ROWS_PER_SLICE, squared_error_backward

FITS = {
    "point_critic": (20_000, 12),
    "key_critic": (50_000, 23),
    "key_pmn": (50_000, 7),
    "ant_critic": (80_000, 41),
}
ONE_PASS = 1 << 62


def _fit_time(net: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, rows: int) -> float:
    optimizer = torch.optim.LBFGS(net.parameters(), max_iter=25, line_search_fn="strong_wolfe")

    def predict(batch: torch.Tensor) -> torch.Tensor:
        return net(batch).squeeze(-1)

    def closure() -> torch.Tensor:
        optimizer.zero_grad(set_to_none=True)
        return squared_error_backward(predict, x, y, None, rows)

    start = time.perf_counter()
    optimizer.step(closure)
    return time.perf_counter() - start


def run(repeats: int = 3, seed: int = 0) -> dict[str, Any]:
    if repeats <= 0:
        raise ValueError(f"repeats must be positive, got {repeats}")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        out: dict[str, Any] = {"rows_per_slice": ROWS_PER_SLICE}
        for name, (rows, inputs) in FITS.items():
            generator = torch.Generator().manual_seed(seed)
            x = torch.rand(rows, inputs, generator=generator) * 2 - 1
            y = (torch.rand(rows, generator=generator) < 0.3).float()
            torch.manual_seed(seed)
            layers: list[torch.nn.Module] = []
            width = inputs
            for _ in range(3):
                layers += [torch.nn.Linear(width, 64), torch.nn.ReLU()]
                width = 64
            net = torch.nn.Sequential(*layers, torch.nn.Linear(width, 1))
            initial = copy.deepcopy(net.state_dict())
            times: dict[str, list[float]] = {"one_pass": [], "sliced": []}
            for _ in range(repeats):  # alternating, from the same weights each time
                for variant, slice_rows in (("one_pass", ONE_PASS), ("sliced", ROWS_PER_SLICE)):
                    net.load_state_dict(initial)
                    times[variant].append(_fit_time(net, x, y, slice_rows))
            one_pass = statistics.median(times["one_pass"])
            sliced = statistics.median(times["sliced"])
            out[f"{name}_one_pass_time"] = one_pass
            out[f"{name}_sliced_time"] = sliced
            out[f"{name}_speedup"] = one_pass / sliced
        return out
    finally:
        torch.set_num_threads(threads)


if __name__ == "__main__":
    print(json.dumps(run(int(sys.argv[1]) if len(sys.argv) > 1 else 3), indent=2))
