"""Does a curriculum forget what it solved? Falls of evaluation success, by maze kind and method.

    .venv/bin/python results/forgetting.py SWEEP_DIR [SWEEP_DIR ...]

Reads every finished discrete-maze run (``done.json``) under the sweep directories and prints
one markdown table, a row per (maze kind, method): how many runs, the median and the largest
*largest fall* (the biggest drop of ``success_rate`` from its running peak to a later row,
:func:`curve_drops.largest_drop`), the share of runs whose largest fall exceeds 0.05 (UST's
falls, evaluation noise and all, stay below that on these mazes), and the mean *gap to the
peak* over the second half of the run (running peak − success, averaged over those rows): a
curriculum that starves regions it has solved shows both. The maze kind is read from the
run's ``gen:`` layout (``paper`` for the paper's maze).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from curve_drops import largest_drop  # noqa: E402  (the script beside this one)

from startcurriculum.report.mazes import maze_key  # noqa: E402
from startcurriculum.report.runs import (  # noqa: E402
    Run,
    differing_settings,
    find_runs,
    split_by_settings,
)

#: a fall larger than this is more than UST's evaluation noise on these mazes
FALL = 0.05


def falls(iterations: np.ndarray, success: np.ndarray) -> tuple[float, float, float]:
    """(largest fall from the running peak, mean gap to the running peak over the second
    half of the rows, the iteration of the largest fall's trough)."""
    peak, trough = largest_drop(success)
    gap = np.maximum.accumulate(success) - success
    return (
        float(success[peak] - success[trough]),
        float(gap[gap.size // 2 :].mean()),
        float(iterations[trough]),
    )


def maze_kind(run: Run) -> str:
    """The run's maze kind from its ``gen:`` layout (``paper`` for the paper's maze), marked
    where its success rule is not ``enter``."""
    layout, rule = maze_key(run)
    kind = layout.split(":")[1] if layout.startswith("gen:") else "paper"
    return kind if rule == "enter" else kind + " (stay)"


def table(roots: list[Path]) -> str:
    by_label: dict[str, list[Run]] = {}
    for root in roots:
        for run in find_runs(root):
            if (run.path / "done.json").exists() and run.task == "maze-discrete":
                by_label.setdefault(run.label, []).append(run)
    groups: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for label, members in by_label.items():
        # a method's variants (another setting than the maze's) are rows of their own,
        # named as the maze report names them
        keys = differing_settings(members, ignore=("task_options.layout",))
        for name, runs in split_by_settings(label, members, keys).items():
            for run in runs:
                groups.setdefault((maze_kind(run), name), []).append(
                    falls(run.metrics["iteration"], run.metrics["success_rate"])
                )
    lines = [
        "| maze kind | method | runs | largest fall: median | max | share > 0.05 "
        "| gap to the peak, 2nd half | trough of the falls > 0.05: median iteration |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (kind, label), values in sorted(groups.items()):
        fall, gap, trough = np.array(values).T
        big = trough[fall > FALL]
        when = f"{np.median(big):.0f}" if big.size else "–"
        lines.append(
            f"| {kind} | {label} | {fall.size} | {np.median(fall):.3f} | {fall.max():.3f} | "
            f"{np.mean(fall > FALL):.2f} | {gap.mean():.3f} | {when} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", nargs="+", type=Path, help="sweep directories")
    print(table(parser.parse_args().roots))


if __name__ == "__main__":
    main()
