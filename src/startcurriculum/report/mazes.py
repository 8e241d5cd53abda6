"""The study over many discrete mazes (the ``generality`` preset): where each curriculum helps.

A *maze* here is one layout under one success rule: runs are grouped by the config's
``task_options.layout`` (a ``gen:`` spec of :mod:`startcurriculum.envs.generate` or a layout
file) and ``task_options.success_rule``, and within a maze by method (:func:`method_label`).
Only finished runs (``done.json``) count, so every method of a maze is compared over the same
iterations.

``write_maze_report`` writes into ``out``:

- ``mazes.md`` / ``mazes.csv``: each maze's statistics (:func:`maze_stats`) and, per method, its
  final success and AUC with 95 % bootstrap intervals and the change against UST on the same
  maze (the difference of means, with a 95 % bootstrap interval over the two sets of runs);
  with fewer than :data:`~startcurriculum.report.stats.FEW_SEEDS` seeds a score shows its
  runs' range and a change its bootstrap bracket marked †, neither called a CI;
- ``across.md`` / ``across.csv``: over the mazes of the ``enter`` rule, each method's IQM and
  P(> UST) with stratified-bootstrap intervals (:mod:`startcurriculum.report.aggregate`; each
  maze a stratum), over all mazes and per maze kind and goal rule; and the success-rule factor:
  each method's AUC gain over UST under ``enter`` and under ``stay`` on the mazes run with both;
- ``diagnostics.md`` / ``diagnostics.csv``: from the runs' map snapshots (iterations ≥ 100),
  where the start distribution put its mass: on cells the agent already solves (Ĵ ≥ 0.9), on
  cells never reached (Ĵ = 0), on dead ends (against their share of the free cells) and on
  dead ends already solved, and how
  many cells it spreads over (the perplexity exp(H(p)) as a fraction of the free cells);
- ``gain_vs_stats.png``: each method's AUC gain over UST per maze against the maze statistics
  and against UST's own AUC there (the room a maze leaves for a curriculum);
- ``profiles.png``: each method's performance profiles of final success and AUC over the
  ``enter`` mazes (the fraction of runs above each τ, each maze weighted equally).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.envs.generate import dead_ends, maze_stats
from startcurriculum.envs.layout import load_layout, paper_layout
from startcurriculum.errors import UserError
from startcurriculum.report.aggregate import (
    REFERENCE,
    aggregate_cell,
    aggregate_heading,
    aggregate_rows,
    few_runs,
)
from startcurriculum.report.groups import (
    AlignedGroup,
    align_group,
    final_success,
    markdown_table,
    method_colours,
    new_figure,
    outside_legend,
)
from startcurriculum.report.maps import load_snapshot, map_snapshots
from startcurriculum.report.runs import Run, differing_settings, find_runs, split_by_settings
from startcurriculum.report.stats import (
    FEW_SEEDS_NOTE,
    area_under_curve,
    bootstrap_ci,
    bootstrap_difference_ci,
    format_interval,
    interval_heading,
    is_confidence_interval,
    performance_profile,
)

#: map snapshots before this iteration say more about the initialisation than the curriculum
DIAGNOSTIC_FROM = 100
#: Ĵ at or above this counts as a cell the agent already solves
SOLVED = 0.9
STAT_KEYS = ("free_cells", "mean_distance", "dead_end_fraction", "mean_corridor_width")
_GEN = re.compile(r"^gen:(?P<kind>[^:]+):(?P<size>[^:]+):(?P<seed>[^:]+)(?::(?P<goal>[^:]+))?$")


#: the settings that make a maze a maze (its key, :func:`maze_key`), not a method's variant
MAZE_KEYS = ("task_options.layout", "task_options.success_rule", "task_options.slip")
#: how a slippery maze's key marks its slip: ``gen:frozen:8x8:3@slip0.333``
SLIP_MARK = "@slip"


def maze_key(run: Run) -> tuple[str, str]:
    """(layout, success rule) of a run; the paper's maze is ``"paper"``, and a maze with slip
    p > 0 is its layout with ``@slip{p}`` appended (the same lake, another task)."""
    options = run.config.get("task_options") or {}
    layout = str(options.get("layout") or "paper")
    slip = float(options.get("slip") or 0.0)
    if slip > 0:
        layout = f"{layout}{SLIP_MARK}{slip:.3g}"
    return layout, str(options.get("success_rule") or "enter")


def _split_slip(layout: str) -> tuple[str, str]:
    """A maze key's layout and its slip mark (empty without slip)."""
    base, mark, slip = layout.partition(SLIP_MARK)
    return base, (f"-slip{slip}" if mark else "")


def maze_name(layout: str, rule: str) -> str:
    """``gen:perfect:17x13:2:dead-end`` → ``perfect-2-dead-end``; a file → its stem; ``-slip{p}``
    appended for a slippery maze, `` (stay)`` under the ``stay`` rule."""
    layout, slip = _split_slip(layout)
    match = _GEN.match(layout)
    if match:
        name = f"{match['kind']}-{match['seed']}-{match['goal'] or 'corner'}{slip}"
    else:
        name = Path(layout).stem + slip
    return name if rule == "enter" else f"{name} (stay)"


def maze_facts(layout: str) -> dict[str, Any]:
    """Kind, goal rule and :func:`maze_stats` of a maze (kind and goal rule ``paper`` for the
    paper's maze, ``file`` for a layout file)."""
    layout, _ = _split_slip(layout)
    maze = paper_layout() if layout == "paper" else load_layout(layout)
    match = _GEN.match(layout)
    other = "paper" if layout == "paper" else "file"
    facts: dict[str, Any] = {
        "kind": match["kind"] if match else other,
        "goal_rule": (match["goal"] or "corner") if match else other,
    }
    facts |= maze_stats(maze)
    facts["free"] = maze.free
    facts["goal_cell"] = maze.goal
    return facts


def study_groups(runs: Sequence[Run]) -> dict[tuple[str, str], dict[str, AlignedGroup]]:
    """Finished discrete-maze runs: maze key → method label → their aligned group; runs of one
    method that differ in more than the seed are split, each part named by what sets it apart
    (:func:`~startcurriculum.report.runs.split_by_settings`)."""
    members: dict[tuple[str, str], dict[str, list[Run]]] = {}
    for run in runs:
        if run.task != "maze-discrete" or not (run.path / "done.json").exists():
            continue
        members.setdefault(maze_key(run), {}).setdefault(run.label, []).append(run)
    # Runs of one method that differ in a setting (a study's variants) are separate rows,
    # split by the settings in which that method's runs differ over the whole study (a maze's
    # own options aside), so that a variant reads the same on every maze.
    by_label: dict[str, list[Run]] = {}
    for methods in members.values():
        for label, runs in methods.items():
            by_label.setdefault(label, []).extend(runs)
    keys = {label: differing_settings(runs, MAZE_KEYS) for label, runs in by_label.items()}
    groups: dict[tuple[str, str], dict[str, AlignedGroup]] = {}
    for key in sorted(members):
        name = maze_name(*key)
        split: dict[str, list[Run]] = {}
        for label, runs in members[key].items():
            for part, part_runs in split_by_settings(label, runs, keys[label]).items():
                if part in split:
                    raise UserError(f"two groups of runs on {name} would both be named {part!r}")
                split[part] = part_runs
        for label in sorted(split, key=lambda label: (label != REFERENCE, label)):
            group = align_group(name, label, sorted(split[label], key=lambda r: r.path))
            if group is not None:
                groups.setdefault(key, {})[label] = group
    return groups


def _scores(group: AlignedGroup) -> tuple[np.ndarray, np.ndarray]:
    final = final_success(group.success)
    auc = np.array([area_under_curve(group.iterations, curve) for curve in group.success])
    return final, auc


def _interval(values: np.ndarray) -> tuple[float, float, float]:
    low, high = bootstrap_ci(values)
    return float(values.mean()), low, high


def _difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    low, high = bootstrap_difference_ci(a, b)
    return float(a.mean() - b.mean()), low, high


def per_maze_rows(
    groups: dict[tuple[str, str], dict[str, AlignedGroup]], facts: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    """One row per maze and method: scores, intervals and the change against UST."""
    rows = []
    for (layout, rule), methods in groups.items():
        reference = methods.get(REFERENCE)
        ref_final, ref_auc = _scores(reference) if reference is not None else (None, None)
        for label, group in methods.items():
            final, auc = _scores(group)
            row: dict[str, Any] = {
                "maze": maze_name(layout, rule),
                "layout": layout,
                "success_rule": rule,
                "kind": facts[layout]["kind"],
                "goal_rule": facts[layout]["goal_rule"],
                **{key: facts[layout][key] for key in STAT_KEYS},
                "method": label,
                "seeds": len(group.runs),
                "iterations": int(group.iterations[-1]),
                "ust_auc": float(ref_auc.mean()) if ref_auc is not None else float("nan"),
                "ust_seeds": len(reference.runs) if reference is not None else 0,
            }
            for name, values, ref in (("final", final, ref_final), ("auc", auc, ref_auc)):
                row[f"{name}_mean"], row[f"{name}_ci_low"], row[f"{name}_ci_high"] = _interval(
                    values
                )
                row[f"{name}_min"], row[f"{name}_max"] = float(values.min()), float(values.max())
                if ref is not None and label != REFERENCE:
                    delta = _difference(values, ref)
                else:
                    delta = (float("nan"),) * 3
                row[f"{name}_gain"], row[f"{name}_gain_ci_low"], row[f"{name}_gain_ci_high"] = delta
            rows.append(row)
    return rows


def across_rows(
    groups: dict[tuple[str, str], dict[str, AlignedGroup]], facts: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    """IQM and P(> UST) over the ``enter`` mazes: all of them, then per kind and per goal rule."""
    enter = {key: methods for key, methods in groups.items() if key[1] == "enter"}
    subsets: list[tuple[str, list[tuple[str, str]]]] = [("all mazes", list(enter))]
    for field in ("kind", "goal_rule"):
        values = sorted({facts[layout][field] for layout, _ in enter})
        for value in values:
            keys = [key for key in enter if facts[key[0]][field] == value]
            subsets.append((f"{field.replace('_', ' ')} = {value}", keys))
    rows = []
    for subset, keys in subsets:
        flat = [group for key in keys for group in enter[key].values()]
        if not flat:
            continue
        for row in aggregate_rows(flat):
            rows.append({"mazes": subset, **row})
    return rows


def rule_rows(groups: dict[tuple[str, str], dict[str, AlignedGroup]]) -> list[dict[str, Any]]:
    """Per maze run under both success rules: each method's AUC gain over UST under each."""
    rows = []
    for (layout, rule), methods in groups.items():
        if rule != "stay" or (layout, "enter") not in groups:
            continue
        enter = groups[layout, "enter"]
        for label in methods:
            if label == REFERENCE or label not in enter:
                continue
            row: dict[str, Any] = {"maze": maze_name(layout, "enter"), "method": label}
            for name, pair in (("enter", enter), ("stay", methods)):
                if REFERENCE not in pair:
                    row[f"{name}_gain"] = row[f"{name}_ci_low"] = row[f"{name}_ci_high"] = np.nan
                    continue
                gain = _difference(_scores(pair[label])[1], _scores(pair[REFERENCE])[1])
                row[f"{name}_gain"], row[f"{name}_ci_low"], row[f"{name}_ci_high"] = gain
                row[f"{name}_runs"] = min(len(pair[label].runs), len(pair[REFERENCE].runs))
                row[f"{name}_ust_auc"] = float(_scores(pair[REFERENCE])[1].mean())
            rows.append(row)
    return rows


def diagnostics(run: Run, free: np.ndarray) -> dict[str, float] | None:
    """Where a run's start distribution sat, averaged over its snapshots from
    :data:`DIAGNOSTIC_FROM` on; None without such snapshots."""
    dead = dead_ends(free)
    values: list[list[float]] = []
    for iteration, path in sorted(map_snapshots(run.path).items()):
        if iteration < DIAGNOSTIC_FROM:
            continue
        snapshot = load_snapshot(path)
        p = np.where(free, np.nan_to_num(snapshot["probabilities"]), 0.0)
        total = p.sum()
        if total <= 0:
            continue
        p = p / total
        j = np.nan_to_num(snapshot["performance"])
        support = p[p > 0]
        perplexity = float(np.exp(-(support * np.log(support)).sum()))
        values.append(
            [
                float(p[free & (j >= SOLVED)].sum()),
                float(p[free & (j <= 0)].sum()),
                float(p[dead].sum()),
                float(p[dead & (j >= SOLVED)].sum()),
                perplexity / int(free.sum()),
            ]
        )
    if not values:
        return None
    mean = np.mean(values, axis=0)
    return {
        "solved_mass": float(mean[0]),
        "unreached_mass": float(mean[1]),
        "dead_end_mass": float(mean[2]),
        "solved_dead_end_mass": float(mean[3]),
        "spread": float(mean[4]),
    }


def diagnostic_rows(
    groups: dict[tuple[str, str], dict[str, AlignedGroup]], facts: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    rows = []
    for (layout, rule), methods in groups.items():
        free = facts[layout]["free"]
        dead_share = float(dead_ends(free).sum() / free.sum())
        for label, group in methods.items():
            found = [d for d in (diagnostics(run, free) for run in group.runs) if d is not None]
            if not found:
                continue
            row: dict[str, Any] = {
                "maze": maze_name(layout, rule),
                "kind": facts[layout]["kind"],
                "success_rule": rule,
                "method": label,
                "runs": len(found),
                "dead_end_share": dead_share,
            }
            for key in found[0]:
                row[key] = float(np.mean([d[key] for d in found]))
            rows.append(row)
    return rows


def write_maze_report(roots: Sequence[Path | str], out: Path | str) -> list[Path]:
    """The study's tables and figure (see the module's text) over the runs under ``roots``."""
    runs = [run for root in roots for run in find_runs(root)]
    groups = study_groups(runs)
    if not groups:
        raise UserError(
            f"no finished maze-discrete runs under {', '.join(map(str, roots))}; "
            "a maze report needs runs with done.json"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    facts = {layout: maze_facts(layout) for layout, _ in groups}
    maze_rows = per_maze_rows(groups, facts)
    written = [
        _write_csv(maze_rows, out / "mazes.csv"),
        _write_mazes_md(maze_rows, facts, groups, out / "mazes.md"),
    ]
    across = across_rows(groups, facts)
    rules = rule_rows(groups)
    written += [_write_csv(across, out / "across.csv"), _write_across_md(across, rules, out)]
    if rules:
        written.append(_write_csv(rules, out / "success_rule.csv"))
    diag = diagnostic_rows(groups, facts)
    if diag:
        written += [_write_csv(diag, out / "diagnostics.csv"), _write_diag_md(diag, out)]
    written.append(_plot_gains(maze_rows, out / "gain_vs_stats.png"))
    written.append(_plot_profiles(groups, out / "profiles.png"))
    return written


def _write_csv(rows: list[dict[str, Any]], path: Path) -> Path:
    fields = list(dict.fromkeys(key for row in rows for key in row))
    with path.open("w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _pm(row: dict[str, Any], name: str, signed: bool = False) -> str:
    """``point [low, high]`` of ``name`` (a ``_mean`` score, or a gain over UST when
    ``signed``); with too few seeds a score's range or a gain's marked bracket."""
    point = float(row[name if signed else f"{name}_mean"])
    low, high = float(row[f"{name}_ci_low"]), float(row[f"{name}_ci_high"])
    if signed:
        runs = min(int(row["seeds"]), int(row["ust_seeds"]))
        return format_interval(point, low, high, runs, signed=True)
    spread = (float(row[f"{name}_min"]), float(row[f"{name}_max"]))
    return format_interval(point, low, high, int(row["seeds"]), spread=spread)


def _write_mazes_md(
    rows: list[dict[str, Any]],
    facts: dict[str, dict[str, Any]],
    groups: dict[tuple[str, str], dict[str, AlignedGroup]],
    path: Path,
) -> Path:
    stats = markdown_table(
        ("maze", "layout", "kind", "goal", "free cells", "mean / max distance", "dead ends",
         "corridor width"),
        [
            (
                maze_name(layout, "enter"),
                f"`{layout}`",
                facts[layout]["kind"],
                facts[layout]["goal_rule"],
                str(facts[layout]["free_cells"]),
                f"{facts[layout]['mean_distance']:.1f} / {facts[layout]['max_distance']}",
                f"{facts[layout]['dead_end_fraction']:.3f}",
                f"{facts[layout]['mean_corridor_width']:.2f}",
            )
            for layout in dict.fromkeys(layout for layout, _ in groups)
        ],
    )  # fmt: skip
    seeds = [int(row["seeds"]) for row in rows]
    gains = [min(int(row["seeds"]), int(row["ust_seeds"])) for row in rows if row["ust_seeds"]]
    scores = markdown_table(
        ("maze", "method", "seeds", f"final success [{interval_heading(seeds)}]",
         f"Δ final vs UST [{interval_heading(gains)}]", f"AUC [{interval_heading(seeds)}]",
         f"Δ AUC vs UST [{interval_heading(gains)}]"),
        [
            (
                row["maze"], row["method"], str(row["seeds"]), _pm(row, "final"),
                _pm(row, "final_gain", signed=True), _pm(row, "auc"),
                _pm(row, "auc_gain", signed=True),
            )
            for row in rows
        ],
    )  # fmt: skip
    text = (
        "Per maze: finished runs only; final success is the mean of the last evaluations, AUC "
        "the normalised area under the learning curve; 95% percentile bootstrap intervals "
        "(10,000 resamples) where a maze has enough seeds; Δ: the difference of the method's "
        "and UST's means on the same maze, its bracket from resampling both sets of runs."
        "\n\n## The mazes\n\n" + stats + "\n## Scores\n\n" + scores
    )
    if not all(is_confidence_interval(n) for n in seeds + gains):
        text += "\n" + FEW_SEEDS_NOTE + "\n"
    path.write_text(text, encoding="utf-8")
    return path


def _write_across_md(rows: list[dict[str, Any]], rules: list[dict[str, Any]], out: Path) -> Path:
    lines = [
        (
            row["mazes"], row["method"], str(row["tasks"]), str(row["runs"]),
            aggregate_cell(row, "iqm_auc"), aggregate_cell(row, "p_auc", 2),
            aggregate_cell(row, "p_final", 2),
        )
        for row in rows
    ]  # fmt: skip
    text = (
        "Across mazes (success rule 'enter'): each maze is a stratum. IQM: interquartile mean "
        "of the runs pooled over the mazes; P(> UST): the probability that a run of the method "
        "beats a run of UST on the same maze, averaged over the mazes; stratified-bootstrap "
        "brackets (runs resampled within each maze), a 95% CI where enough runs stand "
        "behind it.\n\n"
        + markdown_table(
            ("mazes", "method", "mazes (n)", "runs",
             f"IQM AUC [{aggregate_heading(rows, 'iqm_auc')}]",
             f"P(> UST) AUC [{aggregate_heading(rows, 'p_auc')}]",
             f"P(> UST) final [{aggregate_heading(rows, 'p_final')}]"),
            lines,
        )
    )  # fmt: skip
    if few_runs(rows, ("iqm_auc", "p_auc", "p_final")):
        text += "\n" + FEW_SEEDS_NOTE + "\n"
    if rules:
        rule_runs = _rule_runs(rules)
        heading = interval_heading(rule_runs)
        text += (
            "\n## The success rule at the goal\n\nAUC gain over UST on the same maze and rule "
            "(a bootstrap bracket over both sets of runs), and UST's own AUC, under 'enter' "
            "(the paper's rule) and 'stay' (a bump into a wall while on the goal succeeds)."
            "\n\n"
            + markdown_table(
                ("maze", "method", "UST AUC (enter)", f"gain (enter) [{heading}]",
                 "UST AUC (stay)", f"gain (stay) [{heading}]"),
                [
                    (
                        row["maze"], row["method"], f"{row.get('enter_ust_auc', np.nan):.3f}",
                        _rule_cell(row, "enter"),
                        f"{row.get('stay_ust_auc', np.nan):.3f}", _rule_cell(row, "stay"),
                    )
                    for row in rules
                ],
            )
        )  # fmt: skip
        if not all(is_confidence_interval(n) for n in rule_runs):
            text += "\n" + FEW_SEEDS_NOTE + "\n"
    path = out / "across.md"
    path.write_text(text, encoding="utf-8")
    return path


def _rule_cell(row: dict[str, Any], rule: str) -> str:
    low, high = float(row[f"{rule}_ci_low"]), float(row[f"{rule}_ci_high"])
    runs = int(row.get(f"{rule}_runs", 0))
    return format_interval(float(row[f"{rule}_gain"]), low, high, runs, signed=True)


def _rule_runs(rules: list[dict[str, Any]]) -> list[int]:
    return [int(row[f"{rule}_runs"]) for row in rules for rule in ("enter", "stay")
            if f"{rule}_runs" in row]  # fmt: skip


_DIAGNOSTIC_COLUMNS = (
    "solved_mass",
    "unreached_mass",
    "dead_end_mass",
    "dead_end_share",
    "solved_dead_end_mass",
    "spread",
)


def _by_kind(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The diagnostics averaged over the 'enter' mazes of each kind, per method."""
    enter = [row for row in rows if row["success_rule"] == "enter"]
    out = []
    for kind in dict.fromkeys(row["kind"] for row in enter):
        for method in dict.fromkeys(row["method"] for row in enter):
            mine = [row for row in enter if row["kind"] == kind and row["method"] == method]
            if mine:
                means = {
                    key: float(np.mean([row[key] for row in mine])) for key in _DIAGNOSTIC_COLUMNS
                }
                out.append({"maze": f"{kind} ({len(mine)} mazes)", "method": method,
                            "runs": sum(row["runs"] for row in mine), **means})  # fmt: skip
    return out


def _write_diag_md(rows: list[dict[str, Any]], out: Path) -> Path:
    header = (
        "maze", "method", "runs", "on solved", "on unreached", "on dead ends", "dead-end share",
        "on solved dead ends", "spread",
    )  # fmt: skip

    def lines(table: list[dict[str, Any]]) -> list[tuple[str, ...]]:
        return [
            (row["maze"], row["method"], str(row["runs"]),
             *(f"{row[key]:.3f}" for key in _DIAGNOSTIC_COLUMNS))
            for row in table
        ]  # fmt: skip

    text = (
        f"Where the start distribution sat (mean over map snapshots from iteration "
        f"{DIAGNOSTIC_FROM} on, then over runs): its mass on cells already solved (Ĵ ≥ "
        f"{SOLVED}), on cells never reached (Ĵ = 0), on dead ends (next to the dead ends' "
        "share of the free cells) and on dead ends already solved, and its spread exp(H(p)) / "
        "free cells (1: uniform over every free cell).\n\n"
        + "## By kind (success rule 'enter'; the mean over the kind's mazes)\n\n"
        + markdown_table(header, lines(_by_kind(rows)))
        + "\n## By maze\n\n"
        + markdown_table(header, lines(rows))
    )
    path = out / "diagnostics.md"
    path.write_text(text, encoding="utf-8")
    return path


def _plot_profiles(groups: dict[tuple[str, str], dict[str, AlignedGroup]], path: Path) -> Path:
    """Performance profiles over the ``enter`` mazes, each maze a stratum: the fraction of
    runs whose final success (left) or AUC (right) exceeds τ, with pointwise 95 %
    stratified-bootstrap bands; a method on only some mazes is drawn over those."""
    enter = [methods for (_, rule), methods in groups.items() if rule == "enter"]
    labels = list(dict.fromkeys(label for methods in enter for label in methods))
    colours = method_colours(labels)
    taus = np.linspace(0.0, 1.0, 101)
    fig = new_figure(11.5, 3.6)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, index, name in ((axes[0], 0, "final success"), (axes[1], 1, "AUC")):
        for label in labels:
            strata = [_scores(methods[label])[index] for methods in enter if label in methods]
            profile, low, high = performance_profile(strata, taus)
            ax.plot(taus, profile, color=colours[label], label=f"{label} ({len(strata)} mazes)")
            ax.fill_between(taus, low, high, color=colours[label], alpha=0.2, linewidth=0)
        ax.set_xlabel(f"τ ({name})")
        ax.set_xlim(0.0, 1.0)
    axes[0].set_ylabel("fraction of runs above τ")
    outside_legend(fig, axes[0], fontsize=7)
    fig.suptitle("Performance profiles over the mazes (each maze weighted equally)", fontsize=9)
    fig.savefig(path, dpi=120)
    return path


def _plot_gains(rows: list[dict[str, Any]], path: Path) -> Path:
    """AUC gain over UST per maze ('enter' rule) against each maze statistic."""
    enter = [row for row in rows if row["success_rule"] == "enter" and row["method"] != REFERENCE]
    labels = list(dict.fromkeys(row["method"] for row in enter))
    colours = method_colours([REFERENCE, *labels])
    markers = {"perfect": "o", "braided": "s", "rooms": "^", "open": "D", "file": "x"}
    keys = (*STAT_KEYS, "ust_auc")  # the last: how much room UST leaves on the maze
    fig = new_figure(3.6 * len(keys) + 2.0, 3.6)
    axes = fig.subplots(1, len(keys), sharey=True)
    for ax, key in zip(np.atleast_1d(axes), keys, strict=True):
        for label in labels:
            mine = [row for row in enter if row["method"] == label]
            for row in mine:
                ax.errorbar(
                    row[key],
                    row["auc_gain"],
                    yerr=[
                        [max(0.0, row["auc_gain"] - row["auc_gain_ci_low"])],
                        [max(0.0, row["auc_gain_ci_high"] - row["auc_gain"])],
                    ],
                    fmt=markers.get(row["kind"], "o"),
                    color=colours[label],
                    alpha=0.8,
                    markersize=5,
                    capsize=2,
                    label=label if row is mine[0] else None,
                )
        ax.axhline(0.0, color="grey", linewidth=0.8)
        ax.set_xlabel("UST's AUC" if key == "ust_auc" else key.replace("_", " "))
    np.atleast_1d(axes)[0].set_ylabel("AUC gain over UST")
    outside_legend(fig, np.atleast_1d(axes)[0], fontsize=7)
    fig.suptitle(
        "Gain over UST per maze (markers: ○ perfect, □ braided, △ rooms, ◇ open)", fontsize=9
    )
    fig.savefig(path, dpi=120)
    return path
