"""Write the sweeps' time estimates from the committed runs: ``experiments/timings.json``.

``reproduce --help`` and :meth:`Preset.estimated_seconds` estimate a sweep's wall time as runs
× iterations × seconds per iteration of its task. The seconds per iteration are measured, not
set by hand: the mean over every finished committed run under ``results/*/`` (those with a
``sweep.json``) of its last ``wall_time`` over its last iteration. ``wall_time`` covers the
whole run: training, PM refits, ground-truth maps and evaluation. Runs whose wall time is not
their own are left out: a run paused (SIGSTOP), starved of CPU for a stretch, or killed and
resumed has a whole-run rate far above its typical row's, so a run whose rate exceeds 1.5×
the median of its rows' is dropped. The sweeps ran 2 workers on a 2-core machine.

    .venv/bin/python results/timings.py           # rewrite the file
    .venv/bin/python results/timings.py --check   # exit 1 if the file is out of date

Where a task's runs use PM models of different cost (the discrete maze's ground-truth map
pays 4,750 rollouts every l iterations), the file also gives each model's own mean over the
selectors' runs (``by_performance``), which the estimates prefer for selectors, and each
baseline's own mean (``by_baseline``: RC's proposals cost little, ASP's self-play much more),
which they prefer for baselines.

Run it after committing finished runs, and commit the file with them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from startcurriculum.baselines.base import BASELINES
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.report import find_runs

RESULTS = Path(__file__).resolve().parent
#: runs a PM model needs on a task before its own figure replaces the task's
MIN_RUNS = 3
TARGET = RESULTS.parent / "src" / "startcurriculum" / "experiments" / "timings.json"


def measure() -> dict[str, object]:
    per_task: dict[str, list[float]] = {}
    per_model: dict[str, dict[str, list[float]]] = {}
    per_baseline: dict[str, dict[str, list[float]]] = {}
    sweeps = sorted(path.parent for path in RESULTS.glob("*/sweep.json"))
    for sweep in sweeps:
        for run in find_runs(sweep):
            if not (run.path / "done.json").exists():  # still training
                continue
            wall = np.asarray(run.metrics["wall_time"], dtype=float)
            iterations = np.asarray(run.metrics["iteration"], dtype=float)
            if wall.size < 2:
                continue
            seconds = wall[-1] / iterations[-1]
            if seconds > 1.5 * np.median(np.diff(wall) / np.diff(iterations)):
                continue
            per_task.setdefault(run.task, []).append(float(seconds))
            curriculum = str(run.config.get("curriculum"))
            if curriculum in BASELINES:  # its cost is its own proposals', not its side map's
                per_baseline.setdefault(run.task, {}).setdefault(curriculum, []).append(
                    float(seconds)
                )
                continue
            model = str(run.config.get("performance", PERFORMANCE_MODELS.default))
            per_model.setdefault(run.task, {}).setdefault(model, []).append(float(seconds))
    return {
        "generated_by": "results/timings.py",
        "rule": "mean over finished committed runs of last wall_time / last iteration, "
        "runs whose rate exceeds 1.5x their rows' median left out; 2 workers, 2 cores",
        "seconds_per_iteration": {
            task: round(float(np.mean(values)), 4) for task, values in sorted(per_task.items())
        },
        "runs": {task: len(values) for task, values in sorted(per_task.items())},
        # the same by the PM model of the selectors' runs (baselines left out) where a task's
        # models differ in cost (the ground-truth map's rollouts), MIN_RUNS runs or more each
        "by_performance": _by_part(per_model, at_least=2),
        # each baseline's own, MIN_RUNS runs or more
        "by_baseline": _by_part(per_baseline, at_least=1),
        "sweeps": [sweep.name for sweep in sweeps],
    }


def _by_part(seconds: dict[str, dict[str, list[float]]], at_least: int) -> dict:
    """Per task, the mean of each part (a PM model, a baseline) measured in MIN_RUNS runs or
    more; a task only where ``at_least`` of its parts are."""
    return {
        task: {
            name: round(float(np.mean(values)), 4)
            for name, values in sorted(parts.items())
            if len(values) >= MIN_RUNS
        }
        for task, parts in sorted(seconds.items())
        if sum(len(values) >= MIN_RUNS for values in parts.values()) >= at_least
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only say if the file is current")
    args = parser.parse_args()
    text = json.dumps(measure(), indent=2) + "\n"
    if args.check:
        current = TARGET.exists() and TARGET.read_text() == text
        print(f"{TARGET.name} is {'current' if current else 'out of date'}")
        return 0 if current else 1
    TARGET.write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
