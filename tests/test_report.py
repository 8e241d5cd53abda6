"""Tests of startcurriculum.report on small synthetic run directories."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import startcurriculum.report as report
from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.report import (
    find_runs,
    group_runs,
    load_run,
    method_label,
    plot_maps,
    write_report,
)
from startcurriculum.report.stats import area_under_curve, bootstrap_ci, mean_and_sem

HEADER = ("iteration", "env_steps", "extra_steps", "success_rate", "train_success", "time_iter")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def write_run(
    directory: Path,
    method: str,
    seed: int,
    rows: list[tuple[int, int, int, float]],
    trailing: str = "",
) -> Path:
    """A run directory as the trainer writes it. ``method`` is "task/curriculum/performance";
    ``rows`` are (iteration, env_steps, extra_steps, success_rate); ``trailing`` is appended raw
    to the CSV."""
    task, curriculum, performance = method.split("/")
    config = {"task": task, "curriculum": curriculum, "performance": performance, "seed": seed}
    config |= {"iterations": 30, "unknown_key": [1, 2]}
    directory.mkdir(parents=True)
    (directory / "config.json").write_text(json.dumps(config))
    lines = [",".join(HEADER)]
    lines += [f"{t},{env},{extra},{rate},{rate / 2},0.01" for t, env, extra, rate in rows]
    (directory / "metrics.csv").write_text("\n".join(lines) + "\n" + trailing)
    return directory


def write_snapshot(run: Path, iteration: int, nx: int = 6, ny: int = 4) -> None:
    free = np.ones((nx, ny), dtype=bool)
    free[2, 1:] = False  # a wall column, open at the bottom
    x = np.arange(nx)[:, None] * np.ones((1, ny))
    performance = np.where(free, 1.0 - x / (nx - 1), 0.0)
    score = np.abs(np.gradient(performance, axis=0))
    probabilities = np.where(free, score + 1e-3, 0.0)
    (run / "maps").mkdir(exist_ok=True)
    np.savez(
        run / "maps" / f"iter_{iteration:06d}.npz",
        performance=performance,
        score=score,
        probabilities=probabilities / probabilities.sum(),
        free=free,
        goal=np.array([0, 0]),
        iteration=np.array(iteration),
    )


@pytest.fixture
def runs_root(tmp_path: Path) -> Path:
    """Two tasks; on maze-discrete UST (2 seeds) and SG PMM (one seed unfinished, with a cut
    last line); on point-mass one SG run; plus directories that are not complete runs."""
    root = tmp_path / "runs"
    maze = root / "maze-discrete"
    rows = [(0, 0, 10, 0.0), (10, 100, 20, 0.2), (20, 200, 30, 0.4), (30, 300, 40, 0.6)]
    write_run(maze / "ust" / "seed0", "maze-discrete/ust/pmm", 0, rows)
    # (UST is named UST whatever performance measure the config names, but runs with another
    # one would be another experiment, which the report refuses to pool: see the end.)
    rows = [(0, 0, 10, 0.0), (10, 110, 30, 0.4), (20, 220, 50, 0.6), (30, 330, 70, 0.8)]
    write_run(maze / "ust" / "seed1", "maze-discrete/ust/pmm", 1, rows)
    rows = [(0, 0, 0, 0.1), (10, 100, 0, 0.3), (20, 200, 0, 0.9), (30, 300, 0, 1.0)]
    write_run(maze / "sg-pmm" / "seed0", "maze-discrete/sg/pmm", 0, rows)
    rows = [(0, 0, 0, 0.3), (10, 100, 0, 0.5), (20, 200, 0, 0.7)]
    write_run(maze / "sg-pmm" / "seed1", "maze-discrete/sg/pmm", 1, rows, trailing="30,300,0,0.")
    rows = [(t, 10 * t, 200 * t, t / 20) for t in (0, 5, 10, 15, 20)]
    write_run(root / "point-mass" / "sg", "point-mass/sg/truth", 0, rows)
    # Not runs: a config only, metrics only, and a header without rows.
    (root / "broken" / "config_only").mkdir(parents=True)
    (root / "broken" / "config_only" / "config.json").write_text('{"curriculum": "sg"}')
    (root / "broken" / "metrics_only").mkdir(parents=True)
    (root / "broken" / "metrics_only" / "metrics.csv").write_text(",".join(HEADER) + "\n")
    write_run(root / "broken" / "no_rows", "maze-discrete/gs/pmm", 0, [])
    return root


@pytest.mark.parametrize(
    ("curriculum", "performance", "label"),
    [
        ("ust", "pmm", "UST"),
        ("ust", "truth", "UST"),
        ("sg", "truth", "SG"),
        ("sg", "pmm", "SG PMM"),
        ("sg", "visited", "SG VISITED"),
        ("sg", "pmn", "SG PMN"),
        ("sg", "critic", "SG PMN"),
        ("gs", "truth", "GS"),
        ("tpg", "pmm", "TPG PMM"),
        ("spcrl", "visited", "SPCRL VISITED"),
        ("sg", "other", "SG OTHER"),
        ("rc", "pmm", "RC"),
        ("asp", "truth", "ASP"),
        ("asp-rc", "pmm", "ASP-RC"),
        ("sagg-riac", "visited", "SAGG-RIAC"),
    ],
)
def test_method_label(curriculum: str, performance: str, label: str) -> None:
    assert method_label({"curriculum": curriculum, "performance": performance}) == label


def test_find_runs_skips_incomplete_directories(runs_root: Path) -> None:
    runs = find_runs(runs_root)
    names = [run.path.relative_to(runs_root).as_posix() for run in runs]
    assert names == [
        "maze-discrete/sg-pmm/seed0",
        "maze-discrete/sg-pmm/seed1",
        "maze-discrete/ust/seed0",
        "maze-discrete/ust/seed1",
        "point-mass/sg",
    ]
    # A single run directory is its own root.
    assert [run.path for run in find_runs(runs_root / "point-mass" / "sg")] == [runs[-1].path]


def test_group_runs_puts_ust_first(runs_root: Path) -> None:
    groups = group_runs(find_runs(runs_root))
    assert list(groups) == [
        ("maze-discrete", "UST"),
        ("maze-discrete", "SG PMM"),
        ("point-mass", "SG"),
    ]
    assert [run.config["seed"] for run in groups["maze-discrete", "UST"]] == [0, 1]


def test_load_run_ignores_a_cut_last_line(runs_root: Path) -> None:
    run = load_run(runs_root / "maze-discrete" / "sg-pmm" / "seed1")
    assert run.num_rows == 3
    np.testing.assert_array_equal(run.metrics["iteration"], [0, 10, 20])
    assert run.metrics["iteration"].dtype.kind == "i"
    np.testing.assert_allclose(run.metrics["success_rate"], [0.3, 0.5, 0.7])
    assert run.config["seed"] == 1


def rows_of(success: list[float], every: int = 10) -> list[tuple[int, int, int, float]]:
    return [(every * k, 100 * k, 0, rate) for k, rate in enumerate(success)]


@pytest.mark.parametrize("trailing", ["20,200", "20,200,0,0.9,0.9,", "\n", "\n\n"])
def test_partial_or_blank_trailing_lines(tmp_path: Path, trailing: str) -> None:
    run_dir = write_run(tmp_path / "r", "t/sg/pmm", 0, rows_of([0.1, 0.2]), trailing=trailing)
    np.testing.assert_array_equal(load_run(run_dir).metrics["iteration"], [0, 10])


def test_a_last_line_without_its_newline_is_dropped_as_resuming_drops_it(tmp_path: Path) -> None:
    # every field there, but the write may have been cut inside the last number: the report
    # reads the rows a resume keeps (one rule, experiments.rundir.metrics_table)
    run_dir = write_run(tmp_path / "r", "t/sg/pmm", 0, rows_of([0.1]), trailing="10,5,0,0.5,0.2,1")
    np.testing.assert_allclose(load_run(run_dir).metrics["success_rate"], [0.1])
    kept = RunDirectory(run_dir).read_metrics()
    assert [row["iteration"] for row in kept] == ["0"]


def test_resumed_run_keeps_last_row_per_iteration(tmp_path: Path) -> None:
    rows = [(t, t, 0, k / 10) for k, t in enumerate([0, 10, 20, 10, 20, 30])]
    metrics = load_run(write_run(tmp_path / "r", "t/sg/pmm", 0, rows)).metrics
    np.testing.assert_array_equal(metrics["iteration"], [0, 10, 20, 30])
    np.testing.assert_allclose(metrics["success_rate"], [0.0, 0.3, 0.4, 0.5])


def test_malformed_middle_row_is_an_error(tmp_path: Path) -> None:
    run_dir = write_run(tmp_path / "r", "t/sg/pmm", 0, rows_of([0.1]))
    text = (run_dir / "metrics.csv").read_text()
    (run_dir / "metrics.csv").write_text(text + "5,1\n10,2,0,0.2,0.2,0\n")
    with pytest.raises(ValueError, match="row 3 has 2 fields"):
        load_run(run_dir)


def test_missing_column_is_an_error(tmp_path: Path) -> None:
    run_dir = write_run(tmp_path / "r", "t/sg/pmm", 0, rows_of([0.1]))
    (run_dir / "metrics.csv").write_text("iteration,success_rate\n0,0.1\n")
    with pytest.raises(ValueError, match="lacks column\\(s\\) env_steps, extra_steps"):
        load_run(run_dir)


def test_mean_and_sem() -> None:
    values = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 9.0]])
    mean, sem = mean_and_sem(values)
    np.testing.assert_allclose(mean, [3.0, 5.0])
    # Column 1: deviations -3, -1, 4, so s² = 26 / 2 = 13.
    np.testing.assert_allclose(sem, [2.0 / np.sqrt(3), np.sqrt(13.0 / 3)])
    mean, sem = mean_and_sem(values, axis=1)
    np.testing.assert_allclose(mean, [1.5, 3.5, 7.0])
    mean, sem = mean_and_sem(values[:1])
    np.testing.assert_allclose(mean, [1.0, 2.0])
    np.testing.assert_array_equal(sem, [0.0, 0.0])


def test_bootstrap_ci() -> None:
    assert bootstrap_ci(np.full(7, 0.3)) == (0.3, 0.3)
    assert bootstrap_ci(np.array([0.8])) == (0.8, 0.8)
    # Resample means of {0, 1} are 0, ½, 1 with chances ¼, ½, ¼: the 2.5% and 97.5% quantiles
    # are the extremes.
    assert bootstrap_ci(np.array([0.0, 1.0])) == (0.0, 1.0)
    rng = np.random.default_rng(123)
    small, large = rng.normal(0.5, 0.1, size=10), rng.normal(0.5, 0.1, size=1000)
    low, high = bootstrap_ci(small)
    assert low < small.mean() < high
    assert bootstrap_ci(small) == (low, high)  # seeded by default
    large_low, large_high = bootstrap_ci(large)
    assert large_low < large.mean() < large_high
    assert large_high - large_low < high - low
    # The normal approximation: half-width ≈ 1.96 · s / √n.
    half_width = 1.96 * large.std(ddof=1) / np.sqrt(large.size)
    assert (large_high - large_low) / 2 == pytest.approx(half_width, rel=0.1)
    assert bootstrap_ci(small, confidence=0.5)[1] - bootstrap_ci(small, confidence=0.5)[0] < (
        high - low
    )
    with pytest.raises(ValueError):
        bootstrap_ci(np.array([]))


def test_area_under_curve() -> None:
    assert area_under_curve(np.array([0, 10, 20]), np.array([0.0, 0.5, 1.0])) == pytest.approx(0.5)
    # Uneven spacing: (10·½ + 20·1) / 30.
    assert area_under_curve(np.array([0, 10, 30]), np.array([0.0, 1.0, 1.0])) == pytest.approx(
        25 / 30
    )
    assert area_under_curve(np.array([5]), np.array([0.7])) == pytest.approx(0.7)
    with pytest.raises(ValueError):
        area_under_curve(np.array([0, 0]), np.array([0.1, 0.2]))


def test_write_report(runs_root: Path) -> None:
    written = write_report(runs_root)
    out = runs_root / "report"
    assert sorted(path.name for path in written) == [
        "aggregate.csv",
        "aggregate.md",
        "learning_curves_maze-discrete.png",
        "learning_curves_maze-discrete_steps.png",
        "learning_curves_point-mass.png",
        "learning_curves_point-mass_steps.png",
        "performance_profiles.png",
        "summary.csv",
        "summary.md",
        "timing.md",
    ]
    for path in written:
        assert path.parent == out and path.stat().st_size > 0
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_MAGIC

    lines = (out / "summary.md").read_text().splitlines()
    rows = [line.split(" | ") for line in lines if line.startswith("|")]
    assert rows[0][0] == "| task" and "final success [interval]" in rows[0]
    table = {(row[0].lstrip("| "), row[1]): row[2:] for row in rows[2:]}
    # UST: finals are the means of the last 3 rows, 0.4 and 0.6; AUCs 9/30 and 14/30. With 2
    # seeds the brackets are the two runs' range, marked as no CI.
    assert table["maze-discrete", "UST"] == [
        "2", "30", "0.500 (0.400–0.600) †", "0.383 (0.300–0.467) †", "315", "55", "0 |",
    ]  # fmt: skip
    # SG PMM: seed 1 stopped after iteration 20 (its cut line dropped), so both runs are cut
    # to 0, 10, 20. Finals mean(0.1, 0.3, 0.9) = 0.433 and 0.5; AUCs 8/20 and 10/20.
    assert table["maze-discrete", "SG PMM"] == [
        "2", "20", "0.467 (0.433–0.500) †", "0.450 (0.400–0.500) †", "200", "0", "0 |",
    ]  # fmt: skip
    assert table["point-mass", "SG"] == [
        "1", "20", "0.750 (0.750–0.750) †", "0.500 (0.500–0.500) †", "200", "4,000", "0 |",
    ]  # fmt: skip
    assert list(table) == [
        ("maze-discrete", "UST"),
        ("maze-discrete", "SG PMM"),
        ("point-mass", "SG"),
    ]

    with (out / "summary.csv").open() as file:
        summary = list(csv.DictReader(file))
    assert summary[1]["method"] == "SG PMM"
    assert float(summary[1]["final_success_mean"]) == pytest.approx((1.3 / 3 + 0.5) / 2)
    assert float(summary[1]["auc_ci_low"]) == pytest.approx(0.4)
    assert float(summary[0]["extra_steps"]) == pytest.approx(55.0)

    # A second report elsewhere does not pick up the first report's directory as a run.
    assert len(write_report(runs_root, out=runs_root / "again")) == 10


def test_write_report_edge_cases(tmp_path: Path) -> None:
    # Runs of one method that share no evaluation iteration are left out with a warning; a
    # curve whose only evaluation is at step 0 cannot go on a log axis but must not crash.
    write_run(tmp_path / "a", "m/sg/pmm", 0, [(0, 0, 0, 0.0)])
    write_run(tmp_path / "b", "m/sg/pmm", 1, [(5, 0, 0, 0.0), (10, 1, 0, 0.1)])
    write_run(tmp_path / "c", "m/ust/pmm", 0, [(0, 0, 0, 0.25)])
    with pytest.warns(UserWarning, match="left out SG PMM on m: its runs share no evaluation"):
        written = write_report(tmp_path)
    assert len(written) == 8  # curves ×2, summary ×2, timing, aggregate ×2, profiles
    summary = (tmp_path / "report" / "summary.md").read_text().splitlines()
    table = [line for line in summary if line.startswith("|")]
    assert table[2:] == [
        "| m | UST | 1 | 0 | 0.250 (0.250–0.250) † | 0.250 (0.250–0.250) † | 0 | 0 | 0 |"
    ]


def test_write_report_without_runs(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=f"no runs with metrics found under {tmp_path}"):
        write_report(tmp_path)
    assert not (tmp_path / "report").exists()


def _table_rows(path: Path) -> list[list[str]]:
    lines = [line for line in path.read_text().splitlines() if line.startswith("| ")]
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines[1:]]


def test_report_of_several_directories_finished_only(tmp_path: Path) -> None:
    # fig5b next to fig5a: one table over both sweeps; a run still training (no done.json)
    # would cut its method's curve, so --finished-only leaves it out.
    rows = [(0, 0, 0, 0.1), (10, 100, 0, 0.3), (20, 200, 0, 0.5)]
    sym = write_run(tmp_path / "fig5a" / "sg" / "seed_0", "maze/sg/pmm", 0, rows)
    asym = write_run(tmp_path / "fig5b" / "sg" / "seed_0", "maze/sg/pmm", 0, rows[:2])
    config = json.loads((asym / "config.json").read_text()) | {"asymmetric": True}
    (asym / "config.json").write_text(json.dumps(config))
    write_run(tmp_path / "fig5b" / "sg" / "seed_1", "maze/sg/pmm", 1, rows)
    (asym.parent / "seed_1" / "config.json").write_text(json.dumps(config | {"seed": 1}))
    for done in (sym, asym.parent / "seed_1"):
        (done / "done.json").write_text("{}")
    roots = [tmp_path / "fig5a", tmp_path / "fig5b"]
    with pytest.raises(ValueError, match="give --out"):
        write_report(roots)

    write_report(roots, tmp_path / "all")
    table = {row[1]: row for row in _table_rows(tmp_path / "all" / "summary.md")}
    assert set(table) == {"SG PMM", "SG PMM (asym)"}
    assert table["SG PMM (asym)"][2:4] == ["2", "10"]  # cut to the unfinished run's rows

    write_report(roots, tmp_path / "finished", finished_only=True)
    table = {row[1]: row for row in _table_rows(tmp_path / "finished" / "summary.md")}
    assert table["SG PMM (asym)"][2:4] == ["1", "20"]
    assert table["SG PMM"][2:4] == ["1", "20"]

    (sym / "done.json").unlink()
    (asym.parent / "seed_1" / "done.json").unlink()
    with pytest.raises(ValueError, match="no finished runs"):
        write_report(roots, tmp_path / "none", finished_only=True)


def test_plot_maps(runs_root: Path) -> None:
    run = runs_root / "point-mass" / "sg"
    for iteration in (5, 10, 15):
        write_snapshot(run, iteration)
    path = plot_maps(run, 10)
    assert path == run / "maps" / "maps_000010.png"
    assert path.read_bytes()[:8] == PNG_MAGIC
    latest = plot_maps(run)
    assert latest == run / "maps" / "maps_000015.png" and latest.exists()
    custom = plot_maps(run, 5, out=runs_root / "figures" / "m.png")
    assert custom.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(ValueError) as error:
        plot_maps(run, 7)
    assert str(error.value) == f"no map snapshot for iteration 7 in {run}; available: 5, 10, 15"
    with pytest.raises(ValueError, match="no map snapshots"):
        plot_maps(runs_root / "maze-discrete" / "ust" / "seed0")


def test_import_does_not_load_matplotlib() -> None:
    source = str(Path(report.__file__).parents[2])
    env = {**os.environ, "PYTHONPATH": source + os.pathsep + os.environ.get("PYTHONPATH", "")}
    code = "import sys, startcurriculum.report; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


def test_time_breakdown_by_hand(tmp_path: Path) -> None:
    from startcurriculum.report.curves import time_breakdown

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "config.json").write_text(json.dumps({"task": "m", "curriculum": "sg"}))
    (run_dir / "metrics.csv").write_text(
        "iteration,env_steps,extra_steps,success_rate,rollout_time,update_time,"
        "curriculum_time,eval_time,wall_time\n"
        "5,10,0,0.1,0.2,0.4,0.0,1.0,4.0\n"
        "10,20,0,0.2,0.1,0.2,0.1,2.0,7.0\n"
        "12,24,0,0.3,0.5,0.5,0.5,1.0,9.0\n"
    )
    parts = time_breakdown(load_run(run_dir))
    # per-iteration means × iterations since the previous row: 5, 5 and 2
    assert parts["rollouts"] == pytest.approx(5 * 0.2 + 5 * 0.1 + 2 * 0.5)
    assert parts["TRPO updates"] == pytest.approx(5 * 0.4 + 5 * 0.2 + 2 * 0.5)
    assert parts["curriculum (PM refits, ground-truth maps, selection)"] == pytest.approx(1.5)
    assert parts["evaluation"] == pytest.approx(4.0) and parts["wall"] == 9.0


def test_method_label_marks_a_pinned_goal_cell() -> None:
    config = {"curriculum": "sg", "performance": "pmm", "pmm_goal_value": 1.0}
    assert method_label(config) == "SG PMM (goal=1)"
    assert method_label({**config, "pmm_goal_value": None}) == "SG PMM"


def test_method_label_marks_a_pmm_that_keeps_unvisited_cells() -> None:
    config = {"curriculum": "sg", "performance": "pmm", "pmm_unvisited": "keep"}
    assert method_label(config) == "SG PMM (unvisited keep)"
    assert method_label({**config, "pmm_unvisited": "zero"}) == "SG PMM"


def test_method_label_marks_a_share_of_uniform_starts() -> None:
    config = {"curriculum": "sg", "performance": "pmm", "uniform_share": 0.5}
    assert method_label(config) == "SG PMM +0.5 UST"
    assert method_label({**config, "uniform_share": 0.0}) == "SG PMM"
    assert method_label({**config, "uniform_share": "adaptive"}) == "SG PMM +adaptive UST"
    assert method_label({"curriculum": "sg", "performance": "pmm"}) == "SG PMM"  # older runs


def test_method_label_reads_the_settings_blocks() -> None:
    # today's layout; the flat keys of the tests around it are configs of earlier versions
    tpg = {"curriculum": "tpg", "performance": "pmm"}
    assert method_label({**tpg, "selector_options": {"temperature": 1.0}}) == "TPG PMM (η=1)"
    keep = {"curriculum": "sg", "performance": "pmm", "performance_options": {"unvisited": "keep"}}
    assert method_label(keep) == "SG PMM (unvisited keep)"
    assert method_label({"curriculum": "ust", "performance": "pmn"}) == "UST"
    assert method_label({"curriculum": "sg", "performance": "critic"}) == "SG PMN"
    assert method_label({"curriculum": "asp-rc", "baseline_options": {"n_new": 9}}) == "ASP-RC"
    assert method_label({"curriculum": "mine", "performance": "theirs"}) == "MINE THEIRS"


def test_method_label_marks_tpg_over_all_gains() -> None:
    config = {"curriculum": "tpg", "performance": "pmm", "tpg_positive_only": False}
    assert method_label(config) == "TPG PMM (all gains)"
    assert method_label({**config, "tpg_positive_only": True}) == "TPG PMM"


def test_method_label_marks_asymmetric_dynamics() -> None:
    assert method_label({"curriculum": "rc", "asymmetric": True}) == "RC (asym)"
    assert method_label({"curriculum": "sg", "performance": "pmm", "asymmetric": False}) == (
        "SG PMM"
    )


def test_asymmetric_variant_shares_its_methods_colour() -> None:
    from startcurriculum.report.groups import method_colours

    colours = method_colours(["UST", "UST (asym)", "SG PMM", "SG PMM (asym)"])
    assert colours["UST"] == colours["UST (asym)"]
    assert colours["SG PMM"] == colours["SG PMM (asym)"]
    assert colours["UST"] != colours["SG PMM"]


def test_a_methods_variants_share_its_colour_but_not_a_line_style() -> None:
    from startcurriculum.report.groups import line_styles, method_colours

    labels = ["RC", "RC (batch_size=10000)", "SG PMM", "SG PMM (cell_size=0.5)"]
    labels += [f"SG PMM (k={k})" for k in range(8)]
    colours, styles = method_colours(labels), line_styles(labels)
    assert styles["RC"] == styles["SG PMM"] == "-"
    sg_variants = [styles[label] for label in labels[3:]]
    # seven patterns, then the cycle starts over; none is solid or the one-run dotted line
    assert len({str(style) for style in sg_variants[:7]}) == 7
    assert sg_variants[7] == sg_variants[0]
    assert all(style not in ("-", ":") for style in sg_variants)
    assert styles["RC (batch_size=10000)"] == sg_variants[0]  # counted per method
    assert {colours[label] for label in labels[2:]} == {colours["SG PMM"]}


def test_bootstrap_difference_ci() -> None:
    from startcurriculum.report.stats import bootstrap_difference_ci

    low, high = bootstrap_difference_ci(np.array([0.5, 0.5]), np.array([0.2, 0.2]))
    assert low == pytest.approx(0.3) and high == pytest.approx(0.3)
    a, b = np.array([0.6, 0.7, 0.8]), np.array([0.1, 0.2, 0.3])
    low, high = bootstrap_difference_ci(a, b)
    assert 0.3 < low < 0.5 < high < 0.7
    with pytest.raises(ValueError, match="non-empty"):
        bootstrap_difference_ci(np.array([]), b)


def test_variants_table_pairs_a_variant_with_its_base(tmp_path: Path) -> None:
    for seed, top in enumerate((0.8, 0.6)):
        write_run(
            tmp_path / "sym" / f"s{seed}", "maze/sg/pmm", seed, [(0, 0, 0, 0.1), (5, 1, 0, top)]
        )
        run = write_run(
            tmp_path / "asym" / f"s{seed}",
            "maze/sg/pmm",
            seed,
            [(0, 0, 0, 0.1), (5, 1, 0, top - 0.3)],
        )
        config = json.loads((run / "config.json").read_text()) | {"asymmetric": True}
        (run / "config.json").write_text(json.dumps(config))
    written = write_report([tmp_path / "sym", tmp_path / "asym"], tmp_path / "out")
    assert tmp_path / "out" / "variants.md" in written
    rows = _table_rows(tmp_path / "out" / "variants.md")
    # final = mean over the last 3 rows: (0.1 + top) / 2 for the base, (0.1 + top - 0.3) / 2;
    # resampling the groups independently spans the extremes -0.25 and -0.05
    assert rows == [
        [
            "maze",
            "SG PMM",
            "SG PMM (asym)",
            "5",
            "0.400 (n=2)",
            "0.250 (n=2)",
            "-0.150 [-0.250, -0.050] †",
        ]
    ]
    # without a pair there is no variants table, and an old one is removed
    assert not any(
        p.name == "variants.md" for p in write_report(tmp_path / "sym", tmp_path / "out")
    )
    assert not (tmp_path / "out" / "variants.md").exists()


def test_variants_compare_at_common_iterations(tmp_path: Path) -> None:
    # An unfinished variant is compared with its base at the variant's last evaluation.
    rows = [(0, 0, 0, 0.0), (5, 1, 0, 0.3), (10, 2, 0, 0.6), (15, 3, 0, 0.9)]
    write_run(tmp_path / "base", "maze/tpg/pmm", 0, rows)
    variant = write_run(tmp_path / "all", "maze/tpg/pmm", 0, rows[:3])
    config = json.loads((variant / "config.json").read_text())
    config["selector_options"] = {**config.get("selector_options", {}), "positive_only": False}
    (variant / "config.json").write_text(json.dumps(config))
    write_report(tmp_path, tmp_path / "out")
    (row,) = _table_rows(tmp_path / "out" / "variants.md")
    assert row[1:5] == ["TPG PMM", "TPG PMM (all gains)", "10", "0.300 (n=1)"]
    assert row[6] == "+0.000 [+0.000, +0.000] †"  # 1 run each: a spread, no CI


def test_copied_runs_count_once(tmp_path: Path) -> None:
    rows = [(0, 0, 0, 0.0), (5, 1, 0, 0.5)]
    write_run(tmp_path / "fig3" / "ust" / "seed_0", "maze/ust/pmm", 0, rows)
    shutil.copytree(tmp_path / "fig3", tmp_path / "fig5a")
    write_run(tmp_path / "fig5a" / "ust" / "seed_1", "maze/ust/pmm", 1, rows)
    write_report([tmp_path / "fig3", tmp_path / "fig5a"], tmp_path / "out")
    (row,) = _table_rows(tmp_path / "out" / "summary.md")
    assert row[1:3] == ["UST", "2"]


def _update_config(run: Path, **changes: object) -> None:
    config = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps(config | changes))


def _two_layouts(root: Path) -> None:
    """SG PMM, two seeds on each of two maze layouts, the layout nested under task_options;
    seed 1 on layout b.txt is still training (its last row missing)."""
    rows = [(0, 0, 0, 0.1), (10, 100, 0, 0.3), (20, 200, 0, 0.5)]
    for layout, shift in (("a.txt", 0.0), ("b.txt", 0.2)):
        for seed in (0, 1):
            cut = rows[:2] if (layout, seed) == ("b.txt", 1) else rows
            run = write_run(
                root / layout / f"seed_{seed}",
                "maze/sg/pmm",
                seed,
                [(t, env, extra, rate + shift) for t, env, extra, rate in cut],
            )
            options = {"layout": f"layouts/{layout}", "asymmetric": False}
            _update_config(run, task_options=options, trpo={"batch_size": 3200})


def test_runs_of_one_method_that_differ_beyond_the_seed_are_refused(tmp_path: Path) -> None:
    _two_layouts(tmp_path / "runs")
    with pytest.raises(UserError) as info:
        write_report(tmp_path / "runs", tmp_path / "out")
    message = str(info.value)
    assert "\n" not in message
    assert "runs of SG PMM on maze differ in more than the seed: in task_options.layout " in message
    assert "--group-by task_options.layout" in message and "--label" in message
    assert not (tmp_path / "out").exists()
    # a nested setting other than the layout counts just the same
    run = tmp_path / "runs" / "b.txt" / "seed_0"
    shutil.rmtree(tmp_path / "runs" / "a.txt")
    _update_config(run, trpo={"batch_size": 1600})
    with pytest.raises(ValueError, match="differ in more than the seed: in trpo.batch_size "):
        group_runs(find_runs(tmp_path / "runs"))
    # ... and a key that only one run's config has
    _update_config(run, trpo={"batch_size": 3200}, extra_option=None)
    with pytest.raises(ValueError, match="differ in more than the seed: in extra_option "):
        group_runs(find_runs(tmp_path / "runs"))
    # UST's name ignores the performance model, its runs' configs do not
    write_run(tmp_path / "ust" / "s0", "maze/ust/pmm", 0, rows_of([0.1]))
    write_run(tmp_path / "ust" / "s1", "maze/ust/truth", 1, rows_of([0.1]))
    with pytest.raises(UserError, match="runs of UST on maze differ in more .*: in performance "):
        group_runs(find_runs(tmp_path / "ust"))


def test_group_by_a_nested_config_key(tmp_path: Path) -> None:
    _two_layouts(tmp_path / "runs")
    runs = find_runs(tmp_path / "runs")
    for key in ("task_options.layout", "layout"):  # dotted, or a name found in one place
        groups = group_runs(runs, group_by=[key])
        assert {
            name: [r.config["seed"] for r in members] for (_, name), members in groups.items()
        } == {
            "SG PMM (layout=a.txt)": [0, 1],
            "SG PMM (layout=b.txt)": [0, 1],
        }
    write_report(tmp_path / "runs", tmp_path / "out", group_by=["task_options.layout"])
    table = {row[1]: row for row in _table_rows(tmp_path / "out" / "summary.md")}
    assert table["SG PMM (layout=a.txt)"][2:5] == ["2", "20", "0.300 (0.300–0.300) †"]
    # b.txt's seed 1 stopped at iteration 10: its row is cut there, a.txt's is not
    assert table["SG PMM (layout=b.txt)"][2:5] == ["2", "10", "0.400 (0.400–0.400) †"]
    # a --group-by key that is the same for every group of a method is not shown
    groups = group_runs(runs, group_by=["layout", "asymmetric"])
    assert [name for _, name in groups] == ["SG PMM (layout=a.txt)", "SG PMM (layout=b.txt)"]


def test_a_factor_studys_groups_are_named_by_what_each_changed(tmp_path: Path) -> None:
    """Each group shows the settings in which it departs from the method's defaults, so the
    baseline keeps the plain name and a variant reads the same with or without it."""
    variants = {"base": (3200, 5), "batch": (1600, 5), "rollouts": (3200, 2)}
    for name, (batch, rollouts) in variants.items():
        for seed in (0, 1):
            run = write_run(tmp_path / name / f"seed_{seed}", "maze/sg/pmm", seed, rows_of([0.1]))
            _update_config(
                run, task="maze-discrete", trpo={"batch_size": batch}, eval_rollouts=rollouts
            )
    keys = ["trpo.batch_size", "eval_rollouts"]
    groups = group_runs(find_runs(tmp_path), group_by=keys)
    named = {name: {run.path.parent.name for run in runs} for (_, name), runs in groups.items()}
    assert named == {
        "SG PMM": {"base"},
        "SG PMM (batch_size=1600)": {"batch"},
        "SG PMM (eval_rollouts=2)": {"rollouts"},
    }
    alone = group_runs(find_runs(tmp_path / "batch"), group_by=keys)
    assert [name for _, name in alone] == ["SG PMM (batch_size=1600)"]
    # a preset's key that none of these runs has: refused, or left out on request
    with pytest.raises(UserError, match="no run's config has key 'nope'"):
        group_runs(find_runs(tmp_path), group_by=[*keys, "nope"])
    skipped = group_runs(find_runs(tmp_path), group_by=[*keys, "nope"], skip_missing=True)
    assert [name for _, name in skipped] == [name for _, name in groups]
    # a setting the method's name already states is not said twice
    keep = write_run(tmp_path / "keep" / "seed_0", "maze/sg/pmm", 0, rows_of([0.1]))
    _update_config(keep, task="maze-discrete", performance_options={"unvisited": "keep"})
    named_keep = group_runs(
        find_runs(tmp_path / "keep"), group_by=["performance_options.unvisited"]
    )
    assert [name for _, name in named_keep] == ["SG PMM (unvisited keep)"]


def test_label_template_names_the_groups(tmp_path: Path) -> None:
    _two_layouts(tmp_path / "runs")
    write_report(
        tmp_path / "runs",
        tmp_path / "out",
        group_by=["layout"],
        label="{method} on {task_options.layout}, batch {trpo.batch_size}",
    )
    names = [row[1] for row in _table_rows(tmp_path / "out" / "summary.md")]
    assert names == ["SG PMM on a.txt, batch 3200", "SG PMM on b.txt, batch 3200"]
    runs = find_runs(tmp_path / "runs")
    # a template that gives two groups one name would pool them again: refused
    with pytest.raises(ValueError, match="would both be named 'SG PMM' .*layout = a.txt and b.txt"):
        group_runs(runs, group_by=["layout"], label="{method}")
    with pytest.raises(ValueError, match="--label names \\{nope\\}"):
        group_runs(runs, group_by=["layout"], label="{nope}")
    with pytest.raises(ValueError, match="no run's config has key 'nope'; valid keys are: "):
        group_runs(runs, group_by=["nope"])
    with pytest.raises(ValueError, match="cannot --group-by seed"):
        group_runs(runs, group_by=["seed"])


def test_asymmetric_variant_found_in_a_nested_config(tmp_path: Path) -> None:
    # the method's name does not depend on where the config keeps the setting
    nested = {"curriculum": "sg", "performance": "pmm", "task_options": {"asymmetric": True}}
    assert method_label(nested) == "SG PMM (asym)"
    assert method_label({**nested, "task_options": {"asymmetric": False}}) == "SG PMM"
    rows = [(0, 0, 0, 0.1), (10, 100, 0, 0.3)]
    for name, asymmetric in (("sym", False), ("asym", True)):
        run = write_run(tmp_path / name / "s0", "maze/sg/pmm", 0, rows)
        _update_config(run, task_options={"asymmetric": asymmetric})
    groups = group_runs(find_runs(tmp_path))
    assert [name for _, name in groups] == ["SG PMM", "SG PMM (asym)"]


def test_aggregate_table_by_hand(runs_root: Path) -> None:
    out = runs_root / "report"
    write_report(runs_root)
    with (out / "aggregate.csv").open() as file:
        rows = {row["method"]: row for row in csv.DictReader(file)}
    assert list(rows) == ["UST", "SG PMM", "SG"]
    ust, sg_pmm, sg = rows["UST"], rows["SG PMM"], rows["SG"]
    # UST's finals 0.4 and 0.6 (n = 2: the IQM is their mean); AUCs 9/30 and 14/30
    assert float(ust["iqm_final_point"]) == pytest.approx(0.5)
    assert float(ust["iqm_auc_point"]) == pytest.approx(23 / 60)
    assert ust["reference"] == "" and ust["p_final_point"] == "nan"
    # SG PMM's finals 0.433 and 0.5 against UST's 0.4 and 0.6: each beats 0.4, loses to 0.6,
    # so P = 2/4; AUCs 0.4 and 0.5 against 0.3 and 0.467: 0.4 beats one, 0.5 both, P = 3/4
    assert sg_pmm["reference"] == "UST" and sg_pmm["tasks"] == "1" and sg_pmm["runs"] == "2"
    assert float(sg_pmm["p_final_point"]) == pytest.approx(0.5)
    assert float(sg_pmm["p_auc_point"]) == pytest.approx(0.75)
    # a resample of either method's two runs can hold one run twice: P from 0 to 1 for finals
    assert float(sg_pmm["p_final_ci_low"]) == 0.0 and float(sg_pmm["p_final_ci_high"]) == 1.0
    # SG on point-mass has no UST on its task: no comparison, but its own IQM (one run)
    assert sg["reference"] == "" and float(sg["iqm_final_ci_low"]) == pytest.approx(0.75)
    table = (out / "aggregate.md").read_text()
    assert (
        "| SG PMM | 1 | 2 | 0.467 [0.433, 0.500] † | 0.450 [0.400, 0.500] † | "
        "0.500 [0.000, 1.000] †" in table
    )
    assert "| SG | 1 | 1 | 0.750 [0.750, 0.750] † | 0.500 [0.500, 0.500] † | – | – |" in table
    assert "IQM AUC [interval]" in table and "† fewer than 5 seeds (runs)" in table
    assert (out / "performance_profiles.png").read_bytes()[:8] == PNG_MAGIC


def test_a_variant_is_compared_with_ust_under_the_same_variant() -> None:
    from startcurriculum.report.aggregate import reference_for

    labels = {"UST", "UST (asym)", "SG PMM", "SG PMM (asym)", "RC (asym)"}
    assert reference_for("SG PMM (asym)", labels) == "UST (asym)"
    assert reference_for("SG PMM", labels) == "UST"
    assert reference_for("UST (asym)", labels) is None
    assert reference_for("UST", labels) is None
    assert reference_for("RC (asym)", {"UST", "RC (asym)"}) == "UST"
    assert reference_for("RC", {"RC"}) is None


def test_a_tpg_temperature_other_than_the_default_names_a_variant():
    from startcurriculum.report.groups import base_method
    from startcurriculum.report.runs import method_label

    base = {"curriculum": "tpg", "performance": "pmm", "tpg_temperature": 0.2}
    assert method_label(base) == "TPG PMM"
    hot = method_label({**base, "tpg_temperature": 1.0})
    assert hot == "TPG PMM (η=1)" and base_method(hot) == "TPG PMM"


def test_brackets_of_fewer_than_five_seeds_are_never_called_a_confidence_interval(tmp_path):
    for seed in range(2):
        write_run(tmp_path / f"few{seed}", "m/sg/pmm", seed, rows_of([0.1, 0.2 + 0.1 * seed]))
    for seed in range(5):
        write_run(tmp_path / f"many{seed}", "m/ust/pmm", seed, rows_of([0.1, 0.3 + 0.1 * seed]))
    write_report(tmp_path)
    text = (tmp_path / "report" / "summary.md").read_text()
    rows = {line.split(" | ")[1]: line for line in text.splitlines() if line.startswith("| m ")}
    # SG PMM's two finals (means of their rows, fewer than 3) are 0.15 and 0.2: their range
    assert "| 0.175 (0.150–0.200) † |" in rows["SG PMM"] and " †" not in rows["UST"]
    assert "[95% CI]" not in text and "final success [interval]" in text
    assert "† fewer than 5 seeds (runs): no confidence interval" in text
    aggregate = (tmp_path / "report" / "aggregate.md").read_text()
    cells = {line.split(" | ")[0]: line for line in aggregate.splitlines() if "| 2 |" in line}
    assert cells["| SG PMM"].count("] †") == 4 and "95% CI" not in aggregate.split("\n\n")[1]
    # five seeds alone: 95 % CIs, called so, and no mark
    write_report([tmp_path / f"many{seed}" for seed in range(5)], tmp_path / "five")
    five = (tmp_path / "five" / "summary.md").read_text()
    assert "final success [95% CI]" in five and "†" not in five
    assert "†" not in (tmp_path / "five" / "aggregate.md").read_text()


def test_a_column_or_a_figure_of_few_runs_is_not_called_95_percent() -> None:
    from startcurriculum.report.aggregate import profile_label, profiles_title
    from startcurriculum.report.stats import interval_heading

    assert interval_heading([]) == "interval"  # an empty column is no CI
    assert interval_heading([5, 8]) == "95% CI" and interval_heading([5, 4]) == "interval"
    assert "95% stratified-bootstrap bands)" in profiles_title([5, 6, 1])  # one run: no band
    assert "† fewer than 5" in profiles_title([5, 4]) and "†" not in profiles_title([5, 5])
    assert profile_label("RC", 4) == "RC (n=4 †)" and profile_label("RC", 5) == "RC (n=5)"


def test_a_profiles_figure_of_few_runs_says_so(tmp_path, monkeypatch) -> None:
    # the figure write_report draws: its title and legend, as passed to matplotlib
    from matplotlib.figure import Figure

    titles: list[str] = []

    def record(self, text, **kw):  # noqa: ANN001, ANN202
        if text.startswith("performance profiles"):
            titles.append(text)

    monkeypatch.setattr(Figure, "suptitle", record)
    for seed in range(2):
        write_run(tmp_path / f"few{seed}", "m/sg/pmm", seed, rows_of([0.1, 0.2 + 0.1 * seed]))
    for seed in range(5):
        write_run(tmp_path / f"many{seed}", "m/ust/pmm", seed, rows_of([0.1, 0.3 + 0.1 * seed]))
    write_report(tmp_path)
    assert titles and "† fewer than 5" in titles[-1]
    titles.clear()
    write_report([tmp_path / f"many{seed}" for seed in range(5)], tmp_path / "five")
    assert titles and titles[-1] == "performance profiles (95% stratified-bootstrap bands)"


@pytest.mark.parametrize("span", [(1.5e4, 4.8e4), (2e3, 9e5), (1.7e4, 1.6e8), (3e5, 3.2e5)])
def test_steps_axis_labels_do_not_overlap(span: tuple[float, float]) -> None:
    from startcurriculum.report.curves import _steps_ticks
    from startcurriculum.report.groups import new_figure

    figure = new_figure(7.0, 4.5)
    axes = figure.add_subplot()
    axes.plot(list(span), [0.0, 1.0])
    axes.set_xscale("log")
    _steps_ticks(axes)
    figure.canvas.draw()
    low, high = axes.get_xlim()
    boxes = [
        label.get_window_extent()
        for label in axes.get_xticklabels(which="both")
        if label.get_text() and low <= label.get_position()[0] <= high
    ]
    assert boxes, "no labelled tick on the steps axis"
    boxes.sort(key=lambda box: box.x0)
    for left, right in zip(boxes, boxes[1:], strict=False):
        assert left.x1 <= right.x0, "two tick labels overlap"


def test_a_method_keeps_its_colour_whatever_else_a_figure_draws() -> None:
    from startcurriculum.report.groups import METHOD_COLOURS, method_colours

    alone = method_colours(["UST", "RC"])
    crowded = method_colours(["SG PMM", "TPG PMM", "RC", "UST", "SPCRL PMM", "My method"])
    assert alone["RC"] == crowded["RC"] == METHOD_COLOURS["RC"]
    assert alone["UST"] == crowded["UST"] == METHOD_COLOURS["UST"]
    assert len(set(METHOD_COLOURS.values())) == len(METHOD_COLOURS)  # no two share one
    # a method the table does not name gets a spare colour, fixed by its name and unlike
    # every other of its figure
    mine = crowded["My method"]
    assert mine not in METHOD_COLOURS.values()
    assert method_colours(["My method"])["My method"] == mine
    two = method_colours(["a", "b", "c", "d", "e", "f", "g", "h"])
    assert len(set(two.values())) == 8


def test_the_legend_sits_outside_the_curves() -> None:
    # the report's figures put the legend right of the axes, never over the curves
    from startcurriculum.report.groups import new_figure, outside_legend

    figure = new_figure(6.0, 3.0)
    axes = figure.add_subplot()
    axes.plot([0, 1], [0, 1], label="UST")
    outside_legend(figure, axes)
    figure.canvas.draw()
    (legend,) = figure.legends
    assert axes.get_legend() is None
    box, plot = legend.get_window_extent(), axes.get_window_extent()
    assert box.x0 >= plot.x1  # wholly right of the plotting area


def test_maps_are_drawn_in_the_tasks_units(tmp_path: Path) -> None:
    from startcurriculum.report.maps import CellGeometry, snapshot_geometry

    point = CellGeometry.of([-0.875, -0.875], 0.25)
    assert point.extent((56, 56)) == (-1.0, 13.0, -1.0, 13.0)  # the box [-1, 13]²
    assert point.place(np.array([43, 43])).tolist() == [9.875, 9.875]
    assert not point.unit_cells and CellGeometry().unit_cells
    arrays = {"performance": np.zeros((56, 56))}
    own = {**arrays, "cell_origin": np.array([-0.875, -0.875]), "cell_size": np.array([0.25] * 2)}
    assert snapshot_geometry(own, tmp_path) == point
    # a snapshot written before the geometry was saved: the run's task tells it
    (tmp_path / "config.json").write_text(json.dumps({"task": "maze-point"}))
    assert snapshot_geometry(arrays, tmp_path) == point
    # and a run whose task cannot be built here is drawn in cells
    (tmp_path / "config.json").write_text(json.dumps({"task": "no-such-task"}))
    assert snapshot_geometry(arrays, tmp_path) == CellGeometry()


def test_success_by_group_of_evaluation_starts_is_its_own_table(tmp_path: Path) -> None:
    """A task's ``success_rate_<group>`` columns (the key insertion's starts in the lock and
    above it) get final success and AUC per group in start_groups.md; an evaluation that drew
    no start of a group (NaN) is left out of that group's numbers, not read as 0."""
    header = ",".join(HEADER) + ",success_rate_in_lock,success_rate_above_lock"
    # (iteration, success in the lock, above it); above-lock drew nothing at 30
    rows = [(0, 0.0, 0.0), (10, 0.5, 0.1), (20, 1.0, 0.2), (30, 1.0, "nan"), (40, 1.0, 0.4)]
    for seed in range(2):
        run = tmp_path / "runs" / f"seed_{seed}"
        run.mkdir(parents=True)
        config = {"task": "key-insertion", "curriculum": "ust", "performance": "pmn", "seed": seed}
        (run / "config.json").write_text(json.dumps(config))
        lines = [header] + [
            f"{t},{100 * t},0,{(inside + 0.5) / 2 if seed else 0.5},0.5,0.01,{inside},{above}"
            for t, inside, above in rows
        ]
        (run / "metrics.csv").write_text("\n".join(lines) + "\n")
    written = write_report(tmp_path / "runs", out=tmp_path / "report")
    assert {path.name for path in written} >= {"start_groups.md", "start_groups.csv"}
    with (tmp_path / "report" / "start_groups.csv").open() as file:
        table = {row["start_group"]: row for row in csv.DictReader(file)}
    assert list(table) == ["in_lock", "above_lock"]
    assert float(table["in_lock"]["final_success_mean"]) == pytest.approx(1.0)
    # trapezoids of 10 iterations each, 0.25 + 0.75 + 1 + 1, over the span of 40
    assert float(table["in_lock"]["auc_mean"]) == pytest.approx(3.0 * 10 / 40)
    # above the lock: the last 3 drawn evaluations are 10, 20 and 40 (30 drew none)
    assert float(table["above_lock"]["final_success_mean"]) == pytest.approx(0.7 / 3)
    assert float(table["above_lock"]["auc_mean"]) == pytest.approx(
        area_under_curve(np.array([0, 10, 20, 40]), np.array([0.0, 0.1, 0.2, 0.4]))
    )
    text = (tmp_path / "report" / "start_groups.md").read_text()
    assert "| key-insertion | UST | above_lock | 2 | 40 | 0.233 (0.233–0.233) † |" in text
    # a group one run never drew is left out, with a warning; the other group stays
    metrics = tmp_path / "runs" / "seed_1" / "metrics.csv"
    text_1 = metrics.read_text().splitlines()
    metrics.write_text(
        "\n".join([text_1[0]] + [line.rsplit(",", 1)[0] + ",nan" for line in text_1[1:]]) + "\n"
    )
    with pytest.warns(UserWarning, match="left out above_lock starts for UST on key-insertion"):
        write_report(tmp_path / "runs", out=tmp_path / "report")
    with (tmp_path / "report" / "start_groups.csv").open() as file:
        assert [row["start_group"] for row in csv.DictReader(file)] == ["in_lock"]
    # a report of runs without such columns removes a stale table
    (tmp_path / "plain").mkdir()
    write_run(tmp_path / "plain" / "seed_0", "maze-discrete/ust/pmm", 0, rows_of([0.1, 0.2]))
    write_report(tmp_path / "plain", out=tmp_path / "report")
    assert not (tmp_path / "report" / "start_groups.md").exists()
    assert not (tmp_path / "report" / "start_groups.csv").exists()
