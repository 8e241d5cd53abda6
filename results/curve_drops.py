"""The largest fall of each run's evaluation success, and what training saw meanwhile.

    .venv/bin/python results/curve_drops.py RUN [RUN ...]

For every run directory (its ``metrics.csv``) finds the largest drop of ``success_rate`` from
a peak to a later trough, and prints one markdown table: the peak and the trough (iteration
and success), and over the iterations from the peak to the trough the mean training success
(``train_success``, the share of the batch's episodes that reached the goal) and, for the
PM-based curricula, the mean number of cells the start distribution draws from
(``start_support``). The same two means over the run's whole length are given beside them for
comparison. A run whose success never falls is listed with a drop of 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from startcurriculum.report.runs import read_metrics


def largest_drop(success: np.ndarray) -> tuple[int, int]:
    """Indices (peak, trough) of the largest fall from a running maximum to a later value."""
    peaks = np.maximum.accumulate(success)
    trough = int(np.argmax(peaks - success))
    peak = int(np.argmax(success[: trough + 1]))
    return peak, trough


def mean_text(values: np.ndarray | None, digits: int) -> str:
    return "–" if values is None or values.size == 0 else f"{values.mean():.{digits}f}"


def row(run: Path) -> str:
    data = read_metrics(run / "metrics.csv")
    if not data or data["success_rate"].size == 0:
        raise SystemExit(f"{run}: metrics.csv has no rows")
    success = data["success_rate"]
    iteration = data["iteration"].astype(int)
    peak, trough = largest_drop(success)
    train = data.get("train_success")
    support = data.get("start_support")
    span = slice(peak, trough + 1)
    return (
        f"| {run} | {iteration[peak]}: {success[peak]:.3f} | {iteration[trough]}: "
        f"{success[trough]:.3f} | {success[peak] - success[trough]:.3f} | "
        f"{mean_text(None if train is None else train[span], 3)} | "
        f"{mean_text(train, 3)} | "
        f"{mean_text(None if support is None else support[span], 0)} | "
        f"{mean_text(support, 0)} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories")
    args = parser.parse_args()
    print(
        "| run | peak (iteration: success) | trough after it | drop | training success, "
        "peak to trough | training success, whole run | start support, peak to trough | "
        "start support, whole run |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for run in args.runs:
        print(row(run))


if __name__ == "__main__":
    main()
