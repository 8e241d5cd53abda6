"""The aggregates that curriculum papers now report (Agarwal et al., NeurIPS 2021): each
method's interquartile mean over runs and tasks with stratified-bootstrap intervals, its
probability of improvement over UST, and performance profiles.

A method is a report label (``"SG PMM"``); its runs on each task form one stratum. Scores are a
run's final success (mean of its last evaluations, as in ``summary.md``) and its normalised
area under the learning curve, both in [0, 1] on every task, so no task normalisation is
needed.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.report.groups import (
    AlignedGroup,
    base_method,
    final_success,
    line_styles,
    method_colours,
    new_figure,
    outside_legend,
)
from startcurriculum.report.stats import (
    FEW_SEEDS_NOTE,
    area_under_curve,
    format_interval,
    interval_heading,
    iqm_ci,
    is_confidence_interval,
    performance_profile,
    probability_of_improvement,
)

#: the method every other is compared with
REFERENCE = "UST"
#: thresholds τ of the performance profiles: success (or AUC) above τ
PROFILE_TAUS = np.linspace(0.0, 1.0, 101)
SCORES = ("final", "auc")
_SCORE_NAMES = {"final": "final success", "auc": "AUC"}
AGGREGATE_COLUMNS = (
    "method",
    "tasks",
    "runs",
    *(f"iqm_{score}_{part}" for score in SCORES for part in ("point", "ci_low", "ci_high")),
    "reference",
    "p_runs",
    *(f"p_{score}_{part}" for score in SCORES for part in ("point", "ci_low", "ci_high")),
)


@dataclass
class MethodScores:
    """One method's run scores, one stratum per task (tasks in report order)."""

    label: str
    tasks: list[str]
    final: list[np.ndarray]
    auc: list[np.ndarray]

    @property
    def runs(self) -> int:
        """The method's runs over all its tasks."""
        return sum(stratum.size for stratum in self.final)

    def by_task(self, score: str) -> dict[str, np.ndarray]:
        return dict(zip(self.tasks, getattr(self, score), strict=True))


def method_scores(groups: list[AlignedGroup]) -> list[MethodScores]:
    """The groups' runs by method label (first-seen order), each task a stratum."""
    methods: dict[str, MethodScores] = {}
    for group in groups:
        entry = methods.setdefault(group.label, MethodScores(group.label, [], [], []))
        entry.tasks.append(group.task)
        entry.final.append(final_success(group.success))
        entry.auc.append(
            np.array([area_under_curve(group.iterations, curve) for curve in group.success])
        )
    return list(methods.values())


def reference_for(label: str, labels: set[str]) -> str | None:
    """The UST a method is compared with: UST under the same variant suffix if the report has
    it (``"SG PMM (asym)"`` → ``"UST (asym)"``), else plain UST; None if there is none, or
    for that UST itself."""
    suffix = label[len(base_method(label)) :]
    for candidate in (REFERENCE + suffix, REFERENCE):
        if candidate in labels:
            return None if candidate == label else candidate
    return None


def aggregate_rows(groups: list[AlignedGroup]) -> list[dict[str, Any]]:
    """One row per method: IQMs of final success and AUC with 95% stratified-bootstrap
    intervals, and P(method > UST) on the tasks both have, with its interval."""
    methods = method_scores(groups)
    by_label = {method.label: method for method in methods}
    rows = []
    for method in methods:
        row: dict[str, Any] = {
            "method": method.label,
            "tasks": len(method.tasks),
            "runs": method.runs,
        }
        for score in SCORES:
            point, low, high = iqm_ci(getattr(method, score))
            row |= {f"iqm_{score}_point": point, f"iqm_{score}_ci_low": low}
            row[f"iqm_{score}_ci_high"] = high
        reference = reference_for(method.label, set(by_label))
        shared = (
            [task for task in method.tasks if task in by_label[reference].tasks]
            if reference is not None
            else []
        )
        row["reference"] = reference if shared else ""
        # the fewer runs of the two sides on the shared tasks: what P's bracket rests on
        row["p_runs"] = (
            min(
                sum(method.by_task("final")[task].size for task in shared),
                sum(by_label[str(reference)].by_task("final")[task].size for task in shared),
            )
            if shared
            else 0
        )
        for score in SCORES:
            if shared:
                mine = method.by_task(score)
                theirs = by_label[str(reference)].by_task(score)
                point, low, high = probability_of_improvement(
                    [mine[task] for task in shared], [theirs[task] for task in shared]
                )
            else:
                point = low = high = float("nan")
            row |= {f"p_{score}_point": point, f"p_{score}_ci_low": low}
            row[f"p_{score}_ci_high"] = high
        rows.append(row)
    return rows


def cell_runs(row: dict[str, Any], name: str) -> int:
    """The runs an aggregate's bracket rests on: the method's for an IQM, the fewer of the
    method's and the reference's on their shared tasks for a P(> UST)."""
    return int(row["p_runs"] if name.startswith("p_") else row["runs"])


def aggregate_cell(row: dict[str, Any], name: str, digits: int = 3) -> str:
    """``point [low, high]``, marked † when the bracket rests on too few runs to be a CI."""
    point, low, high = (float(row[f"{name}_{part}"]) for part in ("point", "ci_low", "ci_high"))
    return format_interval(point, low, high, cell_runs(row, name), digits=digits)


def aggregate_heading(rows: list[dict[str, Any]], name: str) -> str:
    """The bracket label of an aggregate column (``95% CI`` or ``interval``)."""
    return interval_heading(
        [cell_runs(row, name) for row in rows if not np.isnan(float(row[f"{name}_point"]))]
    )


def few_runs(rows: list[dict[str, Any]], names: tuple[str, ...]) -> bool:
    """Whether any shown bracket of ``names`` in ``rows`` rests on too few runs to be a CI."""
    return any(
        not is_confidence_interval(cell_runs(row, name))
        for row in rows
        for name in names
        if not np.isnan(float(row[f"{name}_point"]))
    )


def write_aggregate(groups: list[AlignedGroup], out: Path) -> list[Path]:
    """``aggregate.md``, ``aggregate.csv`` and ``performance_profiles.png`` in ``out``."""
    rows = aggregate_rows(groups)
    csv_path = out / "aggregate.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=AGGREGATE_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    header = (
        "method",
        "tasks",
        "runs",
        f"IQM final success [{aggregate_heading(rows, 'iqm_final')}]",
        f"IQM AUC [{aggregate_heading(rows, 'iqm_auc')}]",
        f"P(> UST) final [{aggregate_heading(rows, 'p_final')}]",
        f"P(> UST) AUC [{aggregate_heading(rows, 'p_auc')}]",
    )
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        cells = (
            str(row["method"]),
            str(row["tasks"]),
            str(row["runs"]),
            aggregate_cell(row, "iqm_final"),
            aggregate_cell(row, "iqm_auc"),
            aggregate_cell(row, "p_final"),
            aggregate_cell(row, "p_auc"),
        )
        lines.append("| " + " | ".join(cells) + " |")
    text = (
        "Aggregates over runs and tasks (Agarwal et al., NeurIPS 2021). IQM: the interquartile "
        "mean of the runs of all tasks pooled (the mean of the middle 50 %, fractional weights "
        "at the quartiles). P(> UST): the probability that a run of the method beats a run of "
        "UST on the same task (Mann-Whitney U / n m, ties ½), averaged over the tasks both "
        "have; under asymmetric dynamics against UST (asym). Brackets: percentile "
        "stratified bootstrap, runs resampled within each task (10,000 resamples), a 95% CI "
        "where enough runs stand behind it. Final success and AUC as in summary.md.\n\n"
        + "\n".join(lines)
        + "\n"
    )
    if few_runs(rows, ("iqm_final", "iqm_auc", "p_final", "p_auc")):
        text += "\n" + FEW_SEEDS_NOTE + "\n"
    md_path = out / "aggregate.md"
    md_path.write_text(text, encoding="utf-8")
    return [
        csv_path,
        md_path,
        _plot_profiles(method_scores(groups), out / "performance_profiles.png"),
    ]


def profile_label(label: str, runs: int) -> str:
    """A banded method's legend entry: its run count, marked † below a confidence interval's."""
    return f"{label} (n={runs}{'' if is_confidence_interval(runs) else ' †'})"


def profiles_title(runs: list[int]) -> str:
    """The profiles figure's title for methods of ``runs`` runs each: 95% bands only where
    every banded method (more than one run) has enough runs for a confidence interval."""
    if all(is_confidence_interval(n) for n in runs if n > 1):
        return "performance profiles (95% stratified-bootstrap bands)"
    return (
        "performance profiles (stratified-bootstrap bands: 95% unmarked; † fewer than 5 "
        "runs: the runs' spread)"
    )


def _plot_profiles(methods: list[MethodScores], path: Path) -> Path:
    """Performance profiles of final success and AUC, with stratified-bootstrap bands: 95%
    bands for the methods of 5 runs or more; the legend marks † those of 2–4 runs, whose band
    is their runs' spread, and a method of one run has its score marked instead of a band."""
    colours = method_colours([method.label for method in methods])
    styles = line_styles([method.label for method in methods])
    figure = new_figure(13.0, 4.5)
    for k, score in enumerate(SCORES):
        axes = figure.add_subplot(1, len(SCORES), k + 1)
        for method in methods:
            profile, low, high = performance_profile(getattr(method, score), PROFILE_TAUS)
            colour = colours[method.label]
            style = styles[method.label]
            runs = method.runs
            if runs == 1:
                # One run's profile is a step down at its score and has no band: mark the score
                # itself so that the step reads as one run, not as a curve.
                value = float(np.concatenate(getattr(method, score))[0])
                axes.plot(
                    PROFILE_TAUS, profile, color=colour, linestyle=":", linewidth=1.0,
                )  # fmt: skip
                axes.plot(
                    [value], [0.5], marker="o", color=colour, linestyle="none",
                    label=f"{method.label} (n=1: its score, no band)",
                )  # fmt: skip
                continue
            axes.plot(
                PROFILE_TAUS,
                profile,
                color=colour,
                linestyle=style,
                label=profile_label(method.label, runs),
            )
            axes.fill_between(PROFILE_TAUS, low, high, color=colour, alpha=0.2, linewidth=0)
        axes.set_xlabel(f"{_SCORE_NAMES[score]} τ")
        axes.set_ylabel(f"fraction of runs with {_SCORE_NAMES[score]} > τ")
        axes.set_xlim(0.0, 1.0)
        axes.set_ylim(-0.02, 1.02)
        axes.grid(alpha=0.3)
        if k == 0:
            outside_legend(figure, axes)
    figure.suptitle(profiles_title([method.runs for method in methods]))
    figure.savefig(path, dpi=120)
    return path
