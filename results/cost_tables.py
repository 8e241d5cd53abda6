"""The cost tables of docs/cluster.md ("What a preset costs"), from the measured seconds per
iteration (``experiments/timings.json``, written by ``results/timings.py``) and, for the second
table, the opt-in speed settings' ratios measured side by side in docs/benchmarks.md.

    .venv/bin/python results/cost_tables.py
"""

from __future__ import annotations

import math

from startcurriculum.experiments.presets import PRESETS, Preset, iteration_seconds

#: a run's iteration under ``--fisher-subsample 5 --critic-iters 5`` (and ``--pmn-fit-iters 5``
#: on the key insertion) against the paper's settings, as a run pays it (docs/benchmarks.md,
#: "The iteration's cost against its floor", 2026-12-23); the ant's without ``--threads 2``,
#: which shortens a run's wall time but not its core-hours
OPT_IN_RATIO = {
    "maze-continuous": 1.91,
    "maze-point": 1.67,
    "key-insertion": 2.02,
    "maze-ant": 1.11,
}
CORES = 64


def _span(minutes: float) -> str:
    return f"{minutes / 60:.1f} h" if minutes >= 100 else f"{minutes:.0f} min"


def _waves(runs: int) -> str:
    waves = math.ceil(runs / CORES)
    return f"{waves} wave{'s' if waves > 1 else ''}"


def _rate(preset: Preset, method: dict) -> float:
    """A method's seconds per iteration: its task's, or its PM model's on that task
    (:func:`iteration_seconds`)."""
    task = str(method.get("task", preset.common.get("task")))
    performance = method.get("performance", preset.common.get("performance"))
    curriculum = method.get("curriculum", preset.common.get("curriculum"))
    rate = iteration_seconds(
        task,
        None if performance is None else str(performance),
        None if curriculum is None else str(curriculum),
    )
    if rate is None:
        raise SystemExit(f"no measured seconds per iteration for {task}")
    return rate


def main() -> None:
    print(
        "| preset | task | paper budget: runs × iterations | core-hours | on 64 cores | "
        "default budget: runs × iterations | core-hours |"
    )
    print("|---|---|---|---|---|---|---|")
    for preset in PRESETS.values():
        per = [_rate(preset, method) for method in preset.methods.values()]
        task = preset.common.get("task") or "various"
        seeds, its = preset.default_seeds, preset.default_iterations
        default = f"{seeds * len(per)} × {its} | {seeds * its * sum(per) / 3600:.1f}"
        if preset.paper_seeds:
            runs, its = preset.paper_seeds * len(per), preset.paper_iterations
            hours = preset.paper_seeds * its * sum(per) / 3600
            span = math.ceil(runs / CORES) * its * max(per) / 60
            paper = f"{runs} × {its} | {hours:.1f} | {_span(span)} ({_waves(runs)})"
        else:
            paper = "not in the paper | – | –"
        print(f"| {preset.name} | {task} | {paper} | {default} |")
    print()
    print(
        "| preset | task | paper budget: runs × iterations | core-hours, the paper's settings "
        "| core-hours, the opt-ins | on 64 cores, the opt-ins |"
    )
    print("|---|---|---|---:|---:|---|")
    for preset in PRESETS.values():
        tasks = {m.get("task", preset.common.get("task")) for m in preset.methods.values()}
        if not preset.paper_seeds or len(tasks) != 1:
            continue
        task = tasks.pop()
        if task not in OPT_IN_RATIO:
            continue
        runs, its = preset.paper_seeds * len(preset.methods), preset.paper_iterations
        per = [_rate(preset, method) for method in preset.methods.values()]
        paper = preset.paper_seeds * its * sum(per) / 3600
        ratio = OPT_IN_RATIO[task]
        span = math.ceil(runs / CORES) * its * max(per) / ratio / 60
        print(
            f"| {preset.name} | {task} | {runs} × {its} | {paper:.1f} | {paper / ratio:.1f} | "
            f"{_span(span)} ({_waves(runs)}) |"
        )


if __name__ == "__main__":
    main()
