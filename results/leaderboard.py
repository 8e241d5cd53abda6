"""A leaderboard from a maze report (``startcurriculum maze report``): one row per method.

    .venv/bin/python results/leaderboard.py docs/results/benchmark-newer [--margin 0.02]

Reads the report's ``across.csv`` (IQM AUC and P(> UST) over all mazes, with their
stratified-bootstrap brackets) and ``mazes.csv`` (each maze's mean AUC gain over UST) and prints
a markdown table, best IQM AUC first: the mazes a method ran on, its IQM AUC, P(AUC > UST's),
P(final > UST's) (95 % stratified-bootstrap CIs; † where fewer than 5 runs stand behind one),
the mazes where its mean AUC gain over UST is above +margin and below −margin,
its worst and best maze, and its IQM AUC per maze kind. Only the success rule ``enter``.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from startcurriculum.report.stats import FEW_SEEDS_NOTE, format_interval  # noqa: E402


def _cell(row: dict[str, str], name: str, digits: int) -> str:
    """The bracket as the report prints it: marked † when too few runs stand behind it."""
    runs = int(row["p_runs"] if name.startswith("p_") else row["runs"])
    low, high = float(row[f"{name}_ci_low"]), float(row[f"{name}_ci_high"])
    return format_interval(float(row[f"{name}_point"]), low, high, runs, digits=digits)


def leaderboard(report: Path, margin: float) -> str:
    with (report / "across.csv").open() as handle:
        across = list(csv.DictReader(handle))
    with (report / "mazes.csv").open() as handle:
        mazes = [row for row in csv.DictReader(handle) if row["success_rule"] == "enter"]
    overall = [row for row in across if row["mazes"] == "all mazes"]
    kinds = sorted(
        {row["mazes"][len("kind = ") :] for row in across if row["mazes"].startswith("kind = ")}
    )
    by_kind = {
        (row["mazes"][len("kind = ") :], row["method"]): float(row["iqm_auc_point"])
        for row in across
        if row["mazes"].startswith("kind = ")
    }
    gains: dict[str, list[tuple[float, str]]] = defaultdict(list)
    for row in mazes:
        if row["auc_gain"] != "nan":
            gains[row["method"]].append((float(row["auc_gain"]), row["maze"]))
    header = (
        "method", "mazes", "IQM AUC", "P(AUC > UST)", "P(final > UST)",
        f"mazes > +{margin:g} / < −{margin:g} AUC", "worst maze (Δ AUC)", "best maze (Δ AUC)",
        *(f"IQM AUC {kind}" for kind in kinds),
    )  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in sorted(overall, key=lambda r: -float(r["iqm_auc_point"])):
        method = row["method"]
        mine = sorted(gains.get(method, []))
        wins = sum(gain > margin for gain, _ in mine)
        losses = sum(gain < -margin for gain, _ in mine)
        cells = (
            method,
            row["tasks"],
            _cell(row, "iqm_auc", 3),
            _cell(row, "p_auc", 2),
            _cell(row, "p_final", 2),
            f"{wins} / {losses}" if mine else "–",
            f"{mine[0][1]} ({mine[0][0]:+.3f})" if mine else "–",
            f"{mine[-1][1]} ({mine[-1][0]:+.3f})" if mine else "–",
            *(
                f"{by_kind[kind, method]:.3f}" if (kind, method) in by_kind else "–"
                for kind in kinds
            ),
        )
        lines.append("| " + " | ".join(cells) + " |")
    if any("†" in line for line in lines[2:]):
        lines += ["", FEW_SEEDS_NOTE]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report", type=Path, help="a maze report's directory")
    parser.add_argument("--margin", type=float, default=0.02, help="a maze counts as won or lost")
    args = parser.parse_args()
    print(leaderboard(args.report, args.margin), end="")


if __name__ == "__main__":
    main()
