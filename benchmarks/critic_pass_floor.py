"""The arithmetic floor of a full-batch fit at the paper's settings, on this CPU, one thread.

For each task's batch (rows × observation size), the 3 × 64 ReLU critic's forward pass and its
forward-and-backward pass (one L-BFGS loss-and-gradient evaluation) are timed, medians of 30,
beside the multiply-adds they must do and the rate a plain 64-wide matrix product reaches on
the same rows (the best the passes could do). A pass's floor is its FLOPs at that rate:

- FLOPs of a forward pass = 2 × rows × (obs·64 + 64·64 + 64·64 + 64); a backward pass is about
  twice that (the weights' and the inputs' gradients);
- the critic's fit at the paper's settings is 25 L-BFGS iterations, about 30 evaluations with
  the strong-Wolfe line search (``TRPO.update``'s ``critic_time`` over the evaluations);
  the PMN's (key insertion) the same on its 7-D input.

    PYTHONPATH=src python benchmarks/critic_pass_floor.py
"""

from __future__ import annotations

import statistics
import time

#: task → (rows of its batch, observation size): fig3's continuous maze, fig6a's point maze,
#: fig8's key insertion (its critic, then its 7-D PMN)
SHAPES = {
    "maze-continuous critic": (3_200, 12),
    "maze-point critic": (20_000, 6),
    "key-insertion critic": (50_000, 23),
    "key-insertion PMN": (50_000, 7),
}
EVALUATIONS = 30


def _median(fn, repeats: int = 30) -> float:
    for _ in range(5):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _measure(rows: int, obs: int) -> tuple[float, float, float, float]:
    """Forward GFLOP, the matrix product's GFLOP/s, and the forward and forward-and-backward
    seconds of the critic on ``rows`` × ``obs`` inputs."""
    import torch
    from torch import nn

    net = nn.Sequential(
        nn.Linear(obs, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(),
        nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, 1),
    )  # fmt: skip
    x, y = torch.randn(rows, obs), torch.randn(rows, 1)
    hidden, weight = torch.randn(rows, 64), torch.randn(64, 64)

    def forward() -> None:
        with torch.no_grad():
            net(x)

    def evaluation() -> None:
        net.zero_grad(set_to_none=True)
        ((net(x) - y) ** 2).mean().backward()

    flops = 2 * rows * (obs * 64 + 64 * 64 * 2 + 64)
    rate = 2 * rows * 64 * 64 / _median(lambda: hidden @ weight)
    return flops, rate, _median(forward), _median(evaluation)


def main() -> None:
    import torch

    torch.set_num_threads(1)
    torch.manual_seed(0)
    print(
        "| batch | rows × obs | forward GFLOP | matmul GFLOP/s | forward ms | forward+backward"
        " ms | floor of one evaluation ms | 30 evaluations s (floor) |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name, (rows, obs) in SHAPES.items():
        flops, rate, t_forward, t_evaluation = _measure(rows, obs)
        floor = 3 * flops / rate
        print(
            f"| {name} | {rows:,} × {obs} | {flops / 1e9:.3f} | {rate / 1e9:.0f} | "
            f"{1e3 * t_forward:.2f} | {1e3 * t_evaluation:.2f} | {1e3 * floor:.2f} | "
            f"{EVALUATIONS * t_evaluation:.3f} ({EVALUATIONS * floor:.3f}) |"
        )


if __name__ == "__main__":
    main()
