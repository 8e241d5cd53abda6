"""Learning curves and the summary table over all runs under a directory."""

from __future__ import annotations

import csv
import json
import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import DONE as DONE_FILE
from startcurriculum.report.aggregate import write_aggregate
from startcurriculum.report.groups import (
    FINAL_ROWS,
    AlignedGroup,
    align_group,
    base_method,
    final_success,
    line_styles,
    markdown_table,
    method_colours,
    new_figure,
    outside_legend,
)
from startcurriculum.report.runs import Run, find_runs, group_runs
from startcurriculum.report.stats import (
    FEW_SEEDS_NOTE,
    area_under_curve,
    bootstrap_ci,
    bootstrap_difference_ci,
    format_interval,
    interval_heading,
    is_confidence_interval,
    mean_and_sem,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

SUMMARY_COLUMNS = (
    "task",
    "method",
    "seeds",
    "iterations",
    "final_success_mean",
    "final_success_ci_low",
    "final_success_ci_high",
    "auc_mean",
    "auc_ci_low",
    "auc_ci_high",
    "env_steps",
    "extra_steps",
    "map_steps",
    "final_success_min",
    "final_success_max",
    "auc_min",
    "auc_max",
)


def write_report(
    root: Path | str | Sequence[Path | str],
    out: Path | str | None = None,
    finished_only: bool = False,
    group_by: Sequence[str] = (),
    label: str | None = None,
    skip_missing: bool = False,
) -> list[Path]:
    """Draw learning curves per task and write ``summary.csv``/``summary.md`` (plus the IQM,
    probability-of-improvement and performance-profile aggregates, ``aggregate.md``, and for a
    task that names groups of evaluation starts the success per group, ``start_groups.md``) for
    all runs under ``root`` — one directory, or several drawn together (e.g. a sweep next to
    its ablation), in which case ``out`` is required.

    ``out`` defaults to ``root/"report"``. ``finished_only`` leaves out runs without
    ``done.json`` (still training), which would otherwise cut their method's curve to the
    shortest run. Runs are grouped into rows by task, method and the ``group_by`` config keys,
    and named by the ``label`` template (see :func:`~startcurriculum.report.runs.group_runs`,
    which also says what ``skip_missing`` leaves out);
    runs of one row that differ in anything but the seed are refused. Returns the written
    paths.
    """
    roots = [Path(root)] if isinstance(root, (str, Path)) else [Path(r) for r in root]
    roots = list(dict.fromkeys(roots))
    if not roots:
        raise UserError("report needs at least one directory")
    if out is None and len(roots) > 1:
        raise UserError("give --out when reporting several directories together")
    out = roots[0] / "report" if out is None else Path(out)
    # A run under two of the roots (nested directories) counts once, and so does a run copied
    # between sweeps (run_all.sh reuses fig3's runs in fig5a): same config, same metrics.
    found = {run.path.resolve(): run for r in roots for run in find_runs(r)}
    by_content: dict[tuple[str, tuple[tuple[str, bytes], ...]], Run] = {}
    for run in found.values():
        metrics = tuple((name, np.asarray(v).tobytes()) for name, v in sorted(run.metrics.items()))
        by_content.setdefault((json.dumps(run.config, sort_keys=True), metrics), run)
    runs = sorted(by_content.values(), key=lambda run: run.path)
    if finished_only:
        runs = [run for run in runs if (run.path / DONE_FILE).exists()]
    where = ", ".join(str(r) for r in roots)
    if not runs:
        finished = "finished " if finished_only else ""
        raise UserError(f"no {finished}runs with metrics found under {where}")
    aligned = []
    for (task, name), members in group_runs(runs, group_by, label, skip_missing).items():
        group = align_group(task, name, members)
        if group is None:
            paths = ", ".join(str(run.path) for run in members)
            warnings.warn(
                f"left out {name} on {task}: its runs share no evaluation iteration ({paths})",
                stacklevel=2,
            )
        else:
            aligned.append(group)
    if not aligned:
        raise UserError(f"no runs under {where} share an evaluation iteration with their group")
    out.mkdir(parents=True, exist_ok=True)

    # One colour per method across every figure, so a method is recognisable between tasks.
    def order(label: str) -> tuple[bool, str, str]:  # UST first; a variant after its method
        return base_method(label) != "UST", base_method(label), label

    aligned.sort(key=lambda group: (group.task, order(group.label)))
    labels = sorted({group.label for group in aligned}, key=order)
    written = []
    for task in dict.fromkeys(group.task for group in aligned):
        groups = [group for group in aligned if group.task == task]
        stem = "learning_curves_" + _file_safe(task)
        written.append(_plot_curves(groups, labels, out / f"{stem}.png", steps=False))
        written.append(_plot_curves(groups, labels, out / f"{stem}_steps.png", steps=True))
    rows = [summarise(group) for group in aligned]
    written.append(_write_summary_csv(rows, out / "summary.csv"))
    notes = [(r, _budget_note(r)) for r in roots]
    notes_text = "".join((f"`{r}`: " if len(roots) > 1 and n else "") + n for r, n in notes)
    written.append(_write_summary_md(rows, out / "summary.md", notes_text))
    written.append(_write_timing_md(aligned, out / "timing.md"))
    written += write_aggregate(aligned, out)
    parts = start_group_rows(aligned)
    if parts:
        written += _write_start_groups(parts, out)
    else:  # no task names groups of starts now: a table from an earlier report would be stale
        for name in ("start_groups.csv", "start_groups.md"):
            (out / name).unlink(missing_ok=True)
    variants = _write_variants_md(aligned, out / "variants.md")
    if variants is not None:
        written.append(variants)
    else:  # no pair now: a table from an earlier report would be stale
        (out / "variants.md").unlink(missing_ok=True)
    return written


def _write_variants_md(groups: list[AlignedGroup], path: Path) -> Path | None:
    """Each variant (e.g. "SG PMM (asym)") against its base method on the same task: the
    change of final success with its bootstrap bracket (a 95% CI from enough seeds). None if
    no pair is present."""
    by_key = {(group.task, group.label): group for group in groups}
    lines = []
    sizes: list[int] = []
    for group in groups:
        base = by_key.get((group.task, base_method(group.label)))
        if base is None or base is group:
            continue
        # Compare at the same evaluations: both groups' runs aligned together.
        joint = align_group(group.task, group.label, [*base.runs, *group.runs])
        if joint is None:
            continue
        base_final = final_success(joint.success[: len(base.runs)])
        variant_final = final_success(joint.success[len(base.runs) :])
        low, high = bootstrap_difference_ci(variant_final, base_final)
        runs = min(base_final.size, variant_final.size)
        sizes.append(runs)
        change = variant_final.mean() - base_final.mean()
        cells = (
            group.task,
            base.label,
            group.label,
            str(int(joint.iterations[-1])),
            f"{base_final.mean():.3f} (n={base_final.size})",
            f"{variant_final.mean():.3f} (n={variant_final.size})",
            format_interval(change, low, high, runs, signed=True),
        )
        lines.append("| " + " | ".join(cells) + " |")
    if not lines:
        return None
    header = (
        "task", "method", "variant", "iterations", "final", "variant final",
        f"change [{interval_heading(sizes)}]",
    )  # fmt: skip
    text = (
        f"Final success (each run's mean over its last {FINAL_ROWS} evaluations) of each "
        "variant against its base method; the bracket of the change is a percentile bootstrap "
        "resampling the two groups' runs independently (a 95% CI where both have "
        "enough seeds).\n\n"
        "| "
        + " | ".join(header)
        + " |\n|"
        + "|".join("---" for _ in header)
        + "|\n"
        + "\n".join(lines)
        + "\n"
    )
    if not all(is_confidence_interval(n) for n in sizes):
        text += "\n" + FEW_SEEDS_NOTE + "\n"
    path.write_text(text, encoding="utf-8")
    return path


def summarise(group: AlignedGroup) -> dict[str, object]:
    """One summary row: final success and AUC (means with 95% bootstrap CIs, and the runs'
    range for tables of few seeds) and data cost."""
    final = final_success(group.success)
    auc = np.array([area_under_curve(group.iterations, curve) for curve in group.success])
    return {
        "task": group.task,
        "method": group.label,
        "seeds": len(group.runs),
        "iterations": int(group.iterations[-1]),
        **_score_fields(final, auc),
        "env_steps": float(group.env_steps[:, -1].mean()),
        "extra_steps": float(group.extra_steps[:, -1].mean()),
        "map_steps": float(group.map_steps[:, -1].mean()),
    }


def _score_fields(final: np.ndarray, auc: np.ndarray) -> dict[str, float]:
    """The runs' final success and AUC: means, 95% bootstrap CIs and ranges."""
    fields: dict[str, float] = {}
    for name, values in (("final_success", final), ("auc", auc)):
        low, high = bootstrap_ci(values)
        fields |= {f"{name}_mean": float(values.mean()), f"{name}_ci_low": low}
        fields |= {f"{name}_ci_high": high, f"{name}_min": float(values.min())}
        fields[f"{name}_max"] = float(values.max())
    return fields


START_GROUP_COLUMNS = ("task", "method", "start_group", "seeds", "iterations") + tuple(
    column for column in SUMMARY_COLUMNS if column.startswith(("final_success_", "auc_"))
)


def start_group_rows(groups: list[AlignedGroup]) -> list[dict[str, object]]:
    """Per method and group of evaluation starts (a task's ``success_rate_<group>`` columns,
    e.g. the key insertion's starts in the lock and above it): final success and AUC as in
    the summary, from the evaluations that drew a start of the group (an evaluation of
    random starts may draw none, NaN in metrics.csv). A group some run never drew is left
    out of that method's rows."""
    rows = []
    for group in groups:
        for name, success in group.groups.items():
            drawn = np.isfinite(success)
            last = drawn & (np.cumsum(drawn[:, ::-1], axis=1)[:, ::-1] <= FINAL_ROWS)
            if not np.all(drawn.any(axis=1)):
                warnings.warn(
                    f"left out {name} starts for {group.label} on {group.task}: some of its "
                    "runs' evaluations never drew one",
                    stacklevel=2,
                )
                continue
            final = np.array(
                [curve[keep].mean() for curve, keep in zip(success, last, strict=True)]
            )
            auc = np.array(
                [
                    area_under_curve(group.iterations[keep], curve[keep])
                    for curve, keep in zip(success, drawn, strict=True)
                ]
            )
            rows.append(
                {
                    "task": group.task,
                    "method": group.label,
                    "start_group": name,
                    "seeds": len(group.runs),
                    "iterations": int(group.iterations[-1]),
                    **_score_fields(final, auc),
                }
            )
    return rows


def _write_start_groups(rows: list[dict[str, object]], out: Path) -> list[Path]:
    """``start_groups.csv`` and ``.md``: the rows of :func:`start_group_rows`."""
    with (out / "start_groups.csv").open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=START_GROUP_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    seeds = [int(str(row["seeds"])) for row in rows]
    header = (
        "task",
        "method",
        "evaluation starts",
        "seeds",
        "iterations",
        f"final success [{interval_heading(seeds)}]",
        f"AUC [{interval_heading(seeds)}]",
    )
    lines = [
        [str(row[key]) for key in ("task", "method", "start_group", "seeds", "iterations")]
        + [_interval(row, "final_success"), _interval(row, "auc")]
        for row in rows
    ]
    text = (
        "Success from each group of evaluation starts the task names (metrics.csv's "
        "`success_rate_<group>` columns; the summary's `success_rate` is over all of them). "
        f"Final success: the mean of a run's last {FINAL_ROWS} evaluations that drew a start "
        "of the group; AUC: the area under those evaluations' curve over their own span (where "
        "an evaluation drew no start of a group, its point is left out, so a run's first or "
        "last drawn evaluation bounds the span).\n\n" + markdown_table(header, lines)
    )
    if not all(is_confidence_interval(n) for n in seeds):
        text += "\n" + FEW_SEEDS_NOTE + "\n"
    (out / "start_groups.md").write_text(text, encoding="utf-8")
    return [out / "start_groups.csv", out / "start_groups.md"]


def _write_summary_csv(rows: list[dict[str, object]], path: Path) -> Path:
    with path.open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _budget_note(root: Path) -> str:
    """The sweep's budget next to the paper's, when ``root`` is a sweep (has sweep.json)."""
    manifest = root / "sweep.json"
    if not manifest.exists():
        return ""
    try:
        sweep = json.loads(manifest.read_text())
        paper = (
            f"the paper: {sweep['paper_seeds']} seeds × {sweep['paper_iterations']} iterations"
            if sweep["paper_seeds"]
            else "not an experiment of the paper"
        )
        # The manifest holds the latest invocation; runs kept from a larger one (or copied
        # in) still count, so the table's seed column is the authority.
        return (
            f"Preset `{sweep['preset']}`, last swept with {sweep['seeds']} seeds × "
            f"{sweep['iterations']} iterations per method ({paper}); the `seeds` column "
            "counts the runs found.\n\n"
        )
    except (ValueError, KeyError):
        return ""


STEPS_NOTE = (
    "`env steps`: training steps. `extra steps`: all steps outside training — evaluation "
    "rollouts (the same for every method) plus ground-truth maps; `map steps`: the "
    "ground-truth-map part of them.\n"
)


def _write_summary_md(rows: list[dict[str, object]], path: Path, preamble: str = "") -> Path:
    seeds = [int(str(row["seeds"])) for row in rows]
    header = (
        "task",
        "method",
        "seeds",
        "iterations",
        f"final success [{interval_heading(seeds)}]",
        f"AUC [{interval_heading(seeds)}]",
        "env steps",
        "extra steps",
        "map steps",
    )
    lines = [
        (
            str(row["task"]),
            str(row["method"]),
            str(row["seeds"]),
            str(row["iterations"]),
            _interval(row, "final_success"),
            _interval(row, "auc"),
            f"{row['env_steps']:,.0f}",
            f"{row['extra_steps']:,.0f}",
            f"{row['map_steps']:,.0f}",
        )
        for row in rows
    ]
    text = preamble + markdown_table(header, lines) + "\n" + STEPS_NOTE
    if not all(is_confidence_interval(n) for n in seeds):
        text += "\n\n" + FEW_SEEDS_NOTE
    path.write_text(text, encoding="utf-8")
    return path


#: per-iteration timing columns of metrics.csv (means over the iterations since the last row)
#: and the per-row column of evaluation, summed into a run's time budget
TIMING_PARTS = (
    ("rollouts", "rollout_time"),
    ("TRPO updates", "update_time"),
    ("curriculum (PM refits, ground-truth maps, selection)", "curriculum_time"),
)


def time_breakdown(run: Run) -> dict[str, float]:
    """Seconds a run spent on each part: per-iteration means × iterations, plus evaluation."""
    metrics = run.metrics
    iterations = np.asarray(metrics["iteration"], dtype=float)
    spans = np.diff(np.concatenate([[0.0], iterations]))
    parts = {}
    for name, column in TIMING_PARTS:
        if column in metrics:
            parts[name] = float(np.sum(np.asarray(metrics[column], dtype=float) * spans))
    if "eval_time" in metrics:
        parts["evaluation"] = float(np.sum(np.asarray(metrics["eval_time"], dtype=float)))
    if "wall_time" in metrics:
        parts["wall"] = float(np.asarray(metrics["wall_time"], dtype=float)[-1])
    return parts


def _write_timing_md(groups: list[AlignedGroup], path: Path) -> Path:
    """Where the time goes: mean seconds per run of each method, and the sum over all runs."""
    names = [name for name, _ in TIMING_PARTS] + ["evaluation", "wall"]
    header = ["task", "method", "runs", *names]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    totals = dict.fromkeys(names, 0.0)
    for group in groups:
        breakdowns = [time_breakdown(run) for run in group.runs]
        cells = [group.task, group.label, str(len(group.runs))]
        for name in names:
            values = [b[name] for b in breakdowns if name in b]
            totals[name] += float(np.sum(values)) if values else 0.0
            cells.append(f"{np.mean(values):.1f}" if values else "–")
        lines.append("| " + " | ".join(cells) + " |")
    lines.append(
        "| all | all | "
        + str(sum(len(g.runs) for g in groups))
        + " | "
        + " | ".join(f"{totals[name]:.1f}" for name in names)
        + " |"
    )
    text = (
        "Seconds per run (mean over seeds; the last row sums all runs). `wall` is each run's "
        "own wall-clock time, resumes included; with W parallel workers a sweep takes about "
        "the summed wall time / W.\n\n" + "\n".join(lines) + "\n"
    )
    path.write_text(text, encoding="utf-8")
    return path


def _interval(row: dict[str, object], name: str) -> str:
    mean, low, high, least, most = (
        float(str(row[f"{name}_{part}"])) for part in ("mean", "ci_low", "ci_high", "min", "max")
    )
    return format_interval(mean, low, high, int(str(row["seeds"])), spread=(least, most))


def _file_safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name)


def _plot_curves(groups: list[AlignedGroup], labels: list[str], path: Path, steps: bool) -> Path:
    colours = method_colours(labels)
    styles = line_styles([group.label for group in groups])
    figure = new_figure(9.5, 4.5)
    axes = figure.add_subplot()
    any_shown = False
    for group in groups:
        mean, sem = mean_and_sem(group.success)
        if steps:
            x = group.total_steps.mean(axis=0)
            # A log axis cannot place the zero-step evaluation before training.
            shown = x > 0
        else:
            x = group.iterations.astype(float)
            shown = np.ones_like(x, dtype=bool)
        any_shown |= bool(shown.any())
        colour = colours[group.label]
        style = styles[group.label]
        axes.plot(
            x[shown],
            mean[shown],
            color=colour,
            linestyle=style,
            label=f"{group.label} (n={len(group.runs)})",
        )
        axes.fill_between(
            x[shown],
            (mean - sem)[shown],
            (mean + sem)[shown],
            color=colour,
            alpha=0.25,
            linewidth=0,
        )
    if steps:
        if any_shown:  # matplotlib refuses a log axis without positive data
            axes.set_xscale("log")
            _steps_ticks(axes)
        axes.set_xlabel("environment steps: training + the method's own extra rollouts")
    else:
        axes.set_xlabel("iteration")
    axes.set_ylabel("goal-reaching probability (uniform starts)")
    axes.set_ylim(-0.02, 1.02)
    axes.set_title(f"{groups[0].task}: mean ± standard error over seeds")
    axes.grid(alpha=0.3)
    outside_legend(figure, axes)
    figure.savefig(path, dpi=120)
    return path


def _steps_ticks(axes: Axes) -> None:
    """Labels of a log steps axis that never overlap: 1, 2 and 5 of each decade when the curves
    span at most two decades (else the decades alone), written short (``20k``, ``1.5M``),
    unlabelled minor ticks."""
    from matplotlib.ticker import EngFormatter, LogLocator, NullFormatter

    low, high = axes.get_xlim()
    decades = np.log10(high) - np.log10(low)
    subs = (1.0, 2.0, 5.0) if decades <= 2.0 else (1.0,)
    axes.xaxis.set_major_locator(LogLocator(base=10.0, subs=subs))
    axes.xaxis.set_major_formatter(EngFormatter(sep=""))
    axes.xaxis.set_minor_formatter(NullFormatter())
