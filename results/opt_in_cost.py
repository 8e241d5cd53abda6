"""What the opt-in speed settings cost in learning: each run's success at an iteration and its
AUC up to it (``report.stats.area_under_curve``), runs of the paper's settings beside them.

    .venv/bin/python results/opt_in_cost.py --at 500 \\
        results/fig6a-1500/sg-pmm/seed_0 results/fig6a-1500/sg-pmm/seed_1 \\
        results/opt-in/sg-pmm-fisher5-critic5/seed_0 results/opt-in/sg-pmm-fisher5-critic5/seed_1
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from startcurriculum.report.runs import read_metrics
from startcurriculum.report.stats import area_under_curve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--at", type=int, default=500)
    args = parser.parse_args()
    print(
        f"| run | fisher_subsample | critic_iters | success at {args.at} | AUC to {args.at} | "
        "s / iteration (iteration_time) |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for run in args.runs:
        trpo = json.loads((run / "config.json").read_text())["trpo"]
        metrics = read_metrics(run / "metrics.csv")
        keep = metrics["iteration"] <= args.at
        iterations = np.concatenate([[0], metrics["iteration"][keep]])
        success = np.concatenate([[0.0], metrics["success_rate"][keep]])
        print(
            f"| {run} | {trpo.get('fisher_subsample', 1)} | {trpo['critic_iters']} | "
            f"{success[-1]:.3f} | {area_under_curve(iterations, success):.3f} | "
            f"{np.median(metrics['iteration_time'][keep]):.2f} |"
        )


if __name__ == "__main__":
    main()
