"""Where each key-insertion curriculum draws its training starts: in the lock or above it.

    .venv/bin/python results/key_selection.py results/fig8-400 \
        --out docs/results/fig8-400/selection_in_lock.md

Reads every run's map snapshots (``maps/iter_*.npz``, written every ``snapshot_every``
iterations: the start distribution's ``candidates`` with their ``probabilities`` and the PM
model's ``performance`` J there). For each snapshot it gives the probability the distribution
puts on starts in the lock (the key's tip below the first plate's mid-plane, the split of the
evaluation's ``success_rate_in_lock``) beside the share of the candidates that lie there: a
uniform choice puts exactly that share on them, so the difference is what the curriculum
prefers. The same for the lock's rim (the tip within ``RIM`` of that plane, either side) and
for the starts high above the lock (``HIGH`` or more above it). For runs with a PM model it
also gives the mean J of the candidates in the lock and above it. RC's snapshot is 1,024
equally likely draws from its start buffer, without J.

The markdown table goes to ``--out`` (and stdout), a CSV beside it. Git does not keep the map
snapshots, so this runs on the machine that trained the runs.
"""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.envs.key.key_insertion import IN_LOCK_Z, site_positions
from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import atomic_write, read_arrays
from startcurriculum.report.runs import find_runs

#: what a map snapshot of a space without cells holds
SNAPSHOT_ARRAYS = ("iteration", "candidates", "performance", "probabilities")
#: the lock's rim: the tip within this height of the in-lock plane (z = −0.55), either side
RIM = 0.1
#: high above the lock: the tip at least this far above the in-lock plane
HIGH = 0.15


def snapshot_rows(run: Path) -> list[dict[str, float]]:
    """One row per map snapshot of ``run``: iteration, shares in the lock and mean J."""
    rows = []
    for path in sorted((run / "maps").glob("iter_*.npz")):
        snapshot = read_arrays(path, "map snapshot")
        missing = sorted(set(SNAPSHOT_ARRAYS) - set(snapshot))
        if missing:
            raise UserError(f"map snapshot {path} lacks {', '.join(missing)}")
        candidates = snapshot["candidates"]
        probabilities = snapshot["probabilities"]
        performance = snapshot["performance"]
        iteration = int(snapshot["iteration"])
        tip_z = site_positions(candidates)[:, 0, 2]
        inside = tip_z < IN_LOCK_Z  # key_starts.in_lock_mask's split
        rim = np.abs(tip_z - IN_LOCK_Z) < RIM
        high = tip_z >= IN_LOCK_Z + HIGH
        has_model = bool(np.any(performance != 0.0))
        rows.append(
            {
                "iteration": iteration,
                "candidates_in_lock": float(inside.mean()),
                "probability_in_lock": float(probabilities[inside].sum()),
                "candidates_at_rim": float(rim.mean()),
                "probability_at_rim": float(probabilities[rim].sum()),
                "candidates_high": float(high.mean()),
                "probability_high": float(probabilities[high].sum()),
                "j_in_lock": _mean(performance[inside]) if has_model else np.nan,
                "j_above_lock": _mean(performance[~inside]) if has_model else np.nan,
            }
        )
    return rows


def _mean(values: np.ndarray) -> float:
    """The mean, NaN for no values (the first snapshot's candidates all lie in the lock)."""
    return float(values.mean()) if values.size else np.nan


def _number(value: float) -> str:
    return "–" if np.isnan(value) else f"{value:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep", type=Path, help="a sweep directory of key-insertion runs")
    parser.add_argument("--out", type=Path, required=True, help="the markdown table to write")
    args = parser.parse_args()
    if args.out.suffix != ".md":
        raise SystemExit(f"--out {args.out}: must end in .md (the CSV is written beside it)")
    table: list[dict[str, Any]] = []
    try:
        for run in find_runs(args.sweep):
            if run.task != "key-insertion":
                raise UserError(f"{run.path}: task {run.task!r}, not key-insertion")
            snapshots = snapshot_rows(run.path)
            if not snapshots:
                raise UserError(f"{run.path}: no map snapshots under maps/")
            for snapshot in snapshots:
                table.append({"method": run.label, "seed": run.path.name, **snapshot})
    except UserError as error:
        raise SystemExit(f"key_selection.py: {error}") from None
    if not table:
        raise SystemExit(f"{args.sweep}: no runs (directories with config.json and metrics.csv)")
    lines = [
        "Where each run's start distribution lies, from its map snapshots (`python "
        f"results/key_selection.py {args.sweep} --out {args.out}`; the maps stay on the "
        "training machine, and `results/make_docs.sh` reruns it where they exist). "
        "Each region's cell is the share of the distribution's candidate starts there (a "
        "uniform choice puts this much probability there) → the probability the curriculum "
        "puts there. In the lock: the key's tip below the first plate's mid-plane, "
        f"z < {IN_LOCK_Z}; the rim: {IN_LOCK_Z - RIM:.2f} < z < {IN_LOCK_Z + RIM:.2f}; high "
        f"above: z ≥ {IN_LOCK_Z + HIGH:.2f}. J: the PM model's mean prediction over the "
        "candidates in the lock and above it (– without a model).",
        "",
        "| method | seed | iteration | in the lock | at the rim | high above | "
        "J in the lock | J above the lock |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in table:
        regions = " | ".join(
            f"{_number(row[f'candidates_{region}'])} → {_number(row[f'probability_{region}'])}"
            for region in ("in_lock", "at_rim", "high")
        )
        lines.append(
            f"| {row['method']} | {row['seed']} | {row['iteration']} | {regions} | "
            f"{_number(row['j_in_lock'])} | {_number(row['j_above_lock'])} |"
        )
    text = "\n".join(lines) + "\n"
    write(args.out, text, table)
    print(text, end="")


def write(out: Path, text: str, table: list[dict[str, Any]]) -> None:
    """The markdown ``out`` and the CSV beside it, each replaced whole (``atomic_write``)."""
    spreadsheet = io.StringIO()
    writer = csv.DictWriter(spreadsheet, fieldnames=list(table[0]))
    writer.writeheader()
    writer.writerows(table)
    try:
        atomic_write(out.with_suffix(".csv"), lambda h: h.write(spreadsheet.getvalue()), False)
        atomic_write(out, lambda handle: handle.write(text), binary=False)
    except OSError as error:
        raise SystemExit(f"--out {out}: cannot write ({error})") from None


if __name__ == "__main__":
    main()
