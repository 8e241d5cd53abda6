"""Tables and a figure of the PointMaze SB3 experiment (`run.sh`): success from the fixed
evaluation set against PPO steps, mean over seeds with 95 % bootstrap intervals (with fewer
than 5 seeds the runs' range, marked †), per method.

    .venv/bin/python results/point-maze-sb3/report.py   # writes summary.md and curves.png here
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from startcurriculum.report.stats import (
    FEW_SEEDS_NOTE,
    area_under_curve,
    bootstrap_ci,
    bootstrap_difference_ci,
    format_interval,
    interval_heading,
    is_confidence_interval,
)

HERE = Path(__file__).parent
NAMES = {"sg-pmm": "SG PMM", "ust": "UST"}


def curves(method: str) -> tuple[np.ndarray, np.ndarray]:
    """Steps (K,) and success (seeds, K) of the finished runs of ``method``."""
    runs = []
    for done in sorted((HERE / method).glob("seed_*.done")):
        with done.with_suffix(".csv").open() as handle:
            rows = list(csv.DictReader(handle))
        runs.append(([int(r["steps"]) for r in rows], [float(r["success"]) for r in rows]))
    if not runs:
        return np.zeros(0), np.zeros((0, 0))
    k = min(len(steps) for steps, _ in runs)
    return np.array(runs[0][0][:k]), np.array([success[:k] for _, success in runs])


def main() -> None:
    data = {m: curves(m) for m in NAMES}
    seeds = [success.shape[0] for _, success in data.values() if success.size]
    heading = interval_heading(seeds)
    lines = [
        f"| method | seeds | steps | final success [{heading}] | AUC [{heading}] |",
        "|---|---|---|---|---|",
    ]
    finals, areas = {}, {}
    for method, (steps, success) in data.items():
        if success.size == 0:
            continue
        finals[method] = success[:, -1]
        areas[method] = np.array([area_under_curve(steps, s) for s in success])
        lo, hi = bootstrap_ci(finals[method])
        alo, ahi = bootstrap_ci(areas[method])
        n, final, area = success.shape[0], finals[method], areas[method]
        lines.append(
            f"| {NAMES[method]} | {n} | {steps[-1]:,} | "
            f"{format_interval(final.mean(), lo, hi, n, spread=(final.min(), final.max()))} | "
            f"{format_interval(area.mean(), alo, ahi, n, spread=(area.min(), area.max()))} |"
        )
    if len(finals) == 2:
        lo, hi = bootstrap_difference_ci(finals["sg-pmm"], finals["ust"])
        alo, ahi = bootstrap_difference_ci(areas["sg-pmm"], areas["ust"])
        lines.append("")
        runs = min(finals["sg-pmm"].size, finals["ust"].size)
        final_change = finals["sg-pmm"].mean() - finals["ust"].mean()
        area_change = areas["sg-pmm"].mean() - areas["ust"].mean()
        lines.append(
            f"SG PMM − UST: final {format_interval(final_change, lo, hi, runs, signed=True)}, "
            f"AUC {format_interval(area_change, alo, ahi, runs, signed=True)} (percentile "
            "bootstrap of the difference)."
        )
    if not all(is_confidence_interval(n) for n in seeds):
        lines += ["", FEW_SEEDS_NOTE]
    (HERE / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for method, (steps, success) in data.items():
        if success.size == 0:
            continue
        mean = success.mean(axis=0)
        sem = success.std(axis=0, ddof=1) / np.sqrt(len(success)) if len(success) > 1 else 0
        ax.plot(steps, mean, label=f"{NAMES[method]} ({len(success)} seeds)")
        ax.fill_between(steps, mean - sem, mean + sem, alpha=0.25)
    ax.set_xlabel("PPO environment steps")
    ax.set_ylabel("success from the fixed evaluation set")
    ax.set_title("PointMaze_Medium (goal fixed, sparse), SB3 PPO")
    ax.legend()
    fig.tight_layout()
    fig.savefig(HERE / "curves.png", dpi=120)


if __name__ == "__main__":
    main()
