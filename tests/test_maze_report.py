"""The study over generated mazes (report/mazes.py, ``maze report``) on synthetic run
directories whose scores and start distributions are known."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from startcurriculum.cli import main
from startcurriculum.envs.generate import dead_ends
from startcurriculum.envs.layout import load_layout
from startcurriculum.errors import UserError
from startcurriculum.experiments.presets import GENERALITY_MAZES, PRESETS
from startcurriculum.report.mazes import maze_name, write_maze_report

PERFECT = "gen:perfect:9x7:1:corner"
OPEN = "gen:open:9x7:2:room"
ITERATIONS = (0, 50, 100)


def write_run(
    root: Path,
    layout: str,
    curriculum: str,
    seed: int,
    success: tuple[float, ...],
    rule: str = "enter",
    done: bool = True,
) -> Path:
    """A finished run as the trainer writes it, with success ``success`` at ITERATIONS."""
    directory = root / f"{maze_name(layout, rule)}.{curriculum}" / f"seed_{seed}"
    directory.mkdir(parents=True)
    config = {
        "task": "maze-discrete",
        "curriculum": curriculum,
        "performance": "pmm",
        "seed": seed,
        "task_options": {"layout": layout, "horizon": 100, "success_rule": rule},
    }
    (directory / "config.json").write_text(json.dumps(config))
    lines = ["iteration,env_steps,extra_steps,success_rate"]
    lines += [f"{t},{t * 100},0,{s}" for t, s in zip(ITERATIONS, success, strict=True)]
    (directory / "metrics.csv").write_text("\n".join(lines) + "\n")
    if done:
        (directory / "done.json").write_text("{}")
    return directory


def write_snapshot(run: Path, iteration: int, layout: str, on_dead_ends: bool) -> None:
    """A map snapshot whose start distribution sits wholly on the dead ends (or off them), with
    Ĵ = 1 on the dead ends and 0 elsewhere."""
    free = load_layout(layout).free
    dead = dead_ends(free)
    performance = np.where(dead, 1.0, 0.0)
    probabilities = np.where(dead if on_dead_ends else free & ~dead, 1.0, 0.0)
    probabilities /= probabilities.sum()
    (run / "maps").mkdir(exist_ok=True)
    np.savez(
        run / "maps" / f"iter_{iteration:06d}.npz",
        iteration=np.int64(iteration),
        performance=performance,
        score=performance,
        probabilities=probabilities,
        free=free,
        goal=np.array(load_layout(layout).goal),
    )


def rows_of(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as file:
        return list(csv.DictReader(file))


@pytest.fixture
def study(tmp_path: Path) -> Path:
    root = tmp_path / "study"
    for seed in range(3):
        # SG beats UST by 0.2 everywhere on the perfect maze, loses 0.1 on the open one
        write_run(root, PERFECT, "ust", seed, (0.0, 0.2, 0.4))
        write_run(root, PERFECT, "sg", seed, (0.2, 0.4, 0.6))
        write_run(root, OPEN, "ust", seed, (0.3, 0.5, 0.7))
        write_run(root, OPEN, "sg", seed, (0.2, 0.4, 0.6))
        write_run(root, PERFECT, "ust", seed, (0.5, 0.5, 0.5), rule="stay")
        write_run(root, PERFECT, "sg", seed, (0.5, 0.6, 0.7), rule="stay")
    sg = root / f"{maze_name(PERFECT, 'enter')}.sg"
    for seed in range(3):
        write_snapshot(sg / f"seed_{seed}", 0, PERFECT, on_dead_ends=False)  # before 100: left out
        write_snapshot(sg / f"seed_{seed}", 100, PERFECT, on_dead_ends=True)
    write_run(root, OPEN, "gs", 0, (0.9, 0.9, 0.9), done=False)  # unfinished: left out
    return root


def test_per_maze_scores_and_gains(study: Path, tmp_path: Path):
    write_maze_report([study], tmp_path / "out")
    rows = {(row["maze"], row["method"]): row for row in rows_of(tmp_path / "out" / "mazes.csv")}
    assert set(rows) == {
        ("open-2-room", "UST"),
        ("open-2-room", "SG PMM"),
        ("perfect-1-corner", "UST"),
        ("perfect-1-corner", "SG PMM"),
        ("perfect-1-corner (stay)", "UST"),
        ("perfect-1-corner (stay)", "SG PMM"),
    }
    sg = rows["perfect-1-corner", "SG PMM"]
    # AUC of (0.2, 0.4, 0.6) over equal steps: the trapezoid's mean, 0.4; UST's is 0.2
    assert float(sg["auc_mean"]) == pytest.approx(0.4)
    assert float(sg["auc_gain"]) == pytest.approx(0.2)
    assert float(rows["open-2-room", "SG PMM"]["auc_gain"]) == pytest.approx(-0.1)
    assert rows["perfect-1-corner", "UST"]["auc_gain"] == "nan"
    assert sg["kind"] == "perfect" and sg["goal_rule"] == "corner" and sg["seeds"] == "3"
    assert int(sg["free_cells"]) == int(load_layout(PERFECT).free.sum())
    text = (tmp_path / "out" / "mazes.md").read_text()
    assert "| perfect-1-corner | SG PMM | 3 |" in text and "+0.200" in text
    # 3 seeds a maze: a score's bracket is its runs' range, a gain's a marked spread, no CI
    assert "| 0.400 (0.400–0.400) † | +0.200 [+0.200, +0.200] † |" in text
    assert "95% CI" not in text and "AUC [interval]" in text and "† fewer than 5 seeds" in text
    across = (tmp_path / "out" / "across.md").read_text()  # 6 runs over 2 mazes: a CI
    assert "| all mazes | SG PMM | 2 | 6 | 0.400 [0.400, 0.400] |" in across
    assert "| kind = open | SG PMM | 1 | 3 | 0.400 [0.400, 0.400] † |" in across  # 3 runs


def test_runs_of_one_method_with_other_settings_are_rows_of_their_own(tmp_path: Path):
    """A study's variants (the same curriculum and PM model, one setting changed) are never
    pooled: each is a row named by the setting that sets it apart."""
    root = tmp_path / "variants"
    for seed in range(2):
        write_run(root, PERFECT, "ust", seed, (0.0, 0.2, 0.4))
        write_run(root, PERFECT, "sg", seed, (0.2, 0.4, 0.6))
        for variant, change, success in (
            ("sg-l1", {"update_every": 1}, (0.1, 0.1, 0.1)),
            ("sg-eval2", {"eval_every": 2}, (0.9,) * 3),
        ):
            run = write_run(root, PERFECT, variant, seed, success)
            config = json.loads((run / "config.json").read_text())
            config |= {"curriculum": "sg", **change}
            (run / "config.json").write_text(json.dumps(config))
    # on a second maze only the variant ran: it keeps its name there
    for seed in range(2):
        write_run(root, OPEN, "ust", seed, (0.0, 0.2, 0.4))
        run = write_run(root, OPEN, "sg-l1", seed, (0.3, 0.3, 0.3))
        config = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(
            json.dumps(config | {"curriculum": "sg", "update_every": 1})
        )
    write_maze_report([root], tmp_path / "out")
    found = rows_of(tmp_path / "out" / "mazes.csv")
    assert {row["method"] for row in found if row["maze"] == "open-2-room"} == {
        "UST",
        "SG PMM (update_every=1)",
    }
    rows = {row["method"]: row for row in found if row["maze"] == "perfect-1-corner"}
    assert set(rows) == {"UST", "SG PMM", "SG PMM (update_every=1)", "SG PMM (eval_every=2)"}
    assert float(rows["SG PMM (update_every=1)"]["auc_mean"]) == pytest.approx(0.1)
    assert float(rows["SG PMM (eval_every=2)"]["auc_mean"]) == pytest.approx(0.9)
    assert float(rows["SG PMM"]["auc_mean"]) == pytest.approx(0.4)


def test_across_mazes_kinds_and_the_success_rule(study: Path, tmp_path: Path):
    write_maze_report([study], tmp_path / "out")
    rows = rows_of(tmp_path / "out" / "across.csv")
    across = {(row["mazes"], row["method"]): row for row in rows}
    # SG wins every pair on the perfect maze and loses every pair on the open one
    assert float(across["all mazes", "SG PMM"]["p_auc_point"]) == pytest.approx(0.5)
    assert int(across["all mazes", "SG PMM"]["tasks"]) == 2  # the 'stay' maze is not pooled
    assert float(across["kind = perfect", "SG PMM"]["p_auc_point"]) == pytest.approx(1.0)
    assert float(across["kind = open", "SG PMM"]["p_auc_point"]) == pytest.approx(0.0)
    assert float(across["goal rule = room", "SG PMM"]["p_auc_point"]) == pytest.approx(0.0)
    (rule,) = rows_of(tmp_path / "out" / "success_rule.csv")
    assert rule["maze"] == "perfect-1-corner" and rule["method"] == "SG PMM"
    assert float(rule["enter_gain"]) == pytest.approx(0.2)
    assert float(rule["stay_gain"]) == pytest.approx(0.1)
    assert float(rule["stay_ust_auc"]) == pytest.approx(0.5)


def test_diagnostics_read_the_map_snapshots(study: Path, tmp_path: Path):
    write_maze_report([study], tmp_path / "out")
    (row,) = rows_of(tmp_path / "out" / "diagnostics.csv")
    assert row["maze"] == "perfect-1-corner" and row["method"] == "SG PMM"
    free = load_layout(PERFECT).free
    dead = dead_ends(free)
    # only the snapshot at iteration 100 counts: all mass on the dead ends, which are solved
    assert float(row["dead_end_mass"]) == pytest.approx(1.0)
    assert float(row["solved_mass"]) == pytest.approx(1.0)
    assert float(row["solved_dead_end_mass"]) == pytest.approx(1.0)
    assert float(row["unreached_mass"]) == pytest.approx(0.0)
    assert float(row["dead_end_share"]) == pytest.approx(dead.sum() / free.sum())
    assert float(row["spread"]) == pytest.approx(dead.sum() / free.sum())


def test_the_cli_writes_the_figure_and_refuses_an_empty_study(study: Path, tmp_path, capsys):
    assert main(["maze", "report", str(study), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "gain_vs_stats.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "out" / "profiles.png").read_bytes()[:4] == b"\x89PNG"
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(UserError, match="no finished maze-discrete runs"):
        write_maze_report([empty], tmp_path / "nothing")


def test_the_generality_preset_covers_every_maze_and_rule():
    preset = PRESETS["generality"]
    assert preset.report == "mazes" and preset.default_iterations == 1000
    layouts = {m["task_options"]["layout"] for m in preset.methods.values()}
    assert len(layouts) == len(GENERALITY_MAZES) == 12
    for layout in layouts:  # every maze builds, and the horizon reaches all of it
        from startcurriculum.envs.generate import maze_stats

        assert maze_stats(load_layout(layout))["max_distance"] <= 100
    stay = [m for m in preset.methods.values() if m["task_options"]["success_rule"] == "stay"]
    assert {m["curriculum"] for m in stay} == {"ust", "sg"}
    assert all(m["task_options"]["layout"].endswith(":corner") for m in stay)


def test_the_benchmark_splits_mazes_into_a_tuning_and_a_test_set():
    """Tuning and test share no maze; the tuning set's UST and SG PMM runs are the generality
    study's (the same configs, so its finished runs count); every test maze is within reach."""
    from startcurriculum.envs.generate import maze_stats
    from startcurriculum.experiments.config import TrainConfig

    tuning, test = PRESETS["benchmark-tuning"], PRESETS["benchmark-test"]
    layouts = {
        name: {m["task_options"]["layout"] for m in preset.methods.values()}
        for name, preset in (("tuning", tuning), ("test", test))
    }
    assert not layouts["tuning"] & layouts["test"]
    assert None in layouts["test"]  # the paper's maze is a test task
    assert len(layouts["tuning"]) == 12 and len(layouts["test"]) == 13
    for layout in layouts["test"] - {None}:
        assert maze_stats(load_layout(layout))["max_distance"] <= 100
    generality = PRESETS["generality"].methods
    for slug in ("perfect-1-corner.ust", "open-3-room.sg-pmm"):
        same = [
            TrainConfig.from_dict({**tuning.common, **m}).validate().to_dict()
            for m in (tuning.methods[slug], generality[slug])
        ]
        assert same[0] == same[1]
    shares = {m.get("uniform_share", 0.0) for m in test.methods.values()}
    assert shares == {0.0, 0.5}  # the share chosen on the tuning set


def test_the_frozen_lakes_are_new_tasks_within_reach_and_named_by_their_slip():
    """benchmark-frozen: lakes with holes, none a maze of the tuning set; every start within the
    horizon; the slippery ones are their own mazes in the report."""
    from types import SimpleNamespace

    from startcurriculum.envs.generate import maze_stats
    from startcurriculum.report.mazes import maze_key, maze_name

    frozen, tuning = PRESETS["benchmark-frozen"], PRESETS["benchmark-tuning"]
    lakes = {
        (m["task_options"]["layout"], m["task_options"]["slip"]) for m in frozen.methods.values()
    }
    tuned = {m["task_options"]["layout"] for m in tuning.methods.values()}
    assert len(lakes) == 4 and not {layout for layout, _ in lakes} & tuned
    assert {slip for _, slip in lakes} == {0.0, 1 / 3, 2 / 3}
    for layout, _ in lakes:
        lake = load_layout(layout)
        assert lake.has_holes and maze_stats(lake)["max_distance"] <= 100
    keys = set()
    for slug, method in frozen.methods.items():
        run = SimpleNamespace(config={"task_options": method["task_options"]})
        key = maze_key(run)  # type: ignore[arg-type]
        assert slug.startswith(maze_name(*key) + ".")
        keys.add(key)
    assert len(keys) == 4


def test_the_newer_methods_run_on_the_tuning_mazes_with_the_tuning_sets_baselines():
    """benchmark-newer: the tuning set's mazes; its UST, SG PMM and SG PMM +0.5 UST runs equal
    benchmark-tuning's (copy them in); every newer method of the registries is there."""
    from startcurriculum.experiments.config import TrainConfig

    newer, tuning = PRESETS["benchmark-newer"], PRESETS["benchmark-tuning"]
    layouts = {m["task_options"]["layout"] for m in newer.methods.values()}
    assert layouts == {m["task_options"]["layout"] for m in tuning.methods.values()}
    for slug in ("rooms-2-corner.ust", "braided-1-corner.sg-pmm-u0.5"):
        same = [
            TrainConfig.from_dict({**p.common, **p.methods[slug]}).validate().to_dict()
            for p in (newer, tuning)
        ]
        assert same[0] == same[1]
    curricula = {m["curriculum"] for m in newer.methods.values()}
    assert {"learnability", "sg-graph", "alp-gmm", "demo-reverse", "plr", "vds"} <= curricula
    for slug, method in newer.methods.items():  # every config is a valid run
        TrainConfig.from_dict({**newer.common, **method}).validate()
        assert slug.split(".")[0].count("-") >= 2


def test_the_point_benchmark_runs_fig6a_settings_with_the_default():
    from startcurriculum.experiments.config import TrainConfig

    point, fig6a = PRESETS["benchmark-point"], PRESETS["fig6a"]
    for slug in ("ust", "sg-pmm"):
        same = [
            TrainConfig.from_dict({**p.common, **p.methods[slug]}).validate().to_dict()
            for p in (point, fig6a)
        ]
        assert same[0] == same[1]
    default = TrainConfig.from_dict({**point.common, **point.methods["sg-pmm-u0.5"]}).validate()
    assert default.task == "maze-point" and default.uniform_share == 0.5
    assert (point.default_seeds, point.default_iterations) == (3, 500)


def test_the_point_factor_study_changes_one_thing_per_run():
    """Every run of point-factors is fig6a's SG PMM or RC with exactly one setting changed
    (the cell size brings its evaluation rollouts with it: 528 episodes either way)."""
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.sweep import merge_settings

    study, fig6a = PRESETS["point-factors"], PRESETS["fig6a"]

    def flat(config: dict, prefix: str = "") -> dict:
        out = {}
        for key, value in config.items():
            if isinstance(value, dict) and value:
                out.update(flat(value, f"{prefix}{key}."))
            else:
                out[prefix + key] = value
        return out

    base = {
        slug: flat(
            TrainConfig.from_dict(merge_settings(fig6a.common, fig6a.methods[slug]))
            .validate()
            .to_dict()
        )
        for slug in ("sg-pmm", "rc")
    }
    expected = {
        "sg-pmm": set(),
        "rc": set(),
        "sg-pmm-cell0.5": {"task_options.cell_size", "eval_rollouts"},
        "sg-pmm-keep": {"performance_options.unvisited"},
        "sg-pmm-full-one-sided": {"selector_options.half_one_sided"},
        "sg-pmm-tol1.0": {"task_options.goal_tolerance"},
        "rc-tol1.0": {"task_options.goal_tolerance"},
        "sg-pmm-bootstrap": {"task_options.horizon_terminal"},
        "rc-bootstrap": {"task_options.horizon_terminal"},
        "sg-pmm-batch10k": {"trpo.batch_size"},
        "rc-batch10k": {"trpo.batch_size"},
    }
    assert set(study.methods) == set(expected)
    for slug, changed in expected.items():
        config = TrainConfig.from_dict(merge_settings(study.common, study.methods[slug]))
        mine = flat(config.validate().to_dict())
        reference = base["rc" if slug.startswith("rc") else "sg-pmm"]
        differs = {k for k in set(mine) | set(reference) if mine.get(k) != reference.get(k)}
        assert differs == changed, slug
    assert (study.default_seeds, study.default_iterations) == (2, 500)


def test_the_causes_preset_changes_one_thing_of_sg_pmm_and_evaluates_at_the_same_iterations():
    from startcurriculum.experiments.config import TrainConfig

    causes, tuning = PRESETS["benchmark-causes"], PRESETS["benchmark-tuning"]
    maze = "rooms-1-corner"
    for slug in ("ust", "sg-pmm"):  # the same runs as the tuning set's: copied in, skipped
        same = [
            TrainConfig.from_dict({**p.common, **p.methods[f"{maze}.{slug}"]}).validate().to_dict()
            for p in (causes, tuning)
        ]
        assert same[0] == same[1]
    sg = TrainConfig.from_dict({**causes.common, **causes.methods[f"{maze}.sg-pmm"]}).validate()
    variants = {
        slug: TrainConfig.from_dict(
            {**causes.common, **causes.methods[f"{maze}.{slug}"]}
        ).validate()
        for slug in ("sg-pmm-keep", "sg-pmm-l1", "sg-pmm-full-one-sided", "sg-pmm-init-uniform")
    }
    assert variants["sg-pmm-init-uniform"].initial_starts == "uniform" != sg.initial_starts
    assert variants["sg-pmm-keep"].performance_options["unvisited"] == "keep"
    assert not variants["sg-pmm-full-one-sided"].selector_options["half_one_sided"]
    l1 = variants["sg-pmm-l1"]
    # evaluations every 5 iterations either way
    assert l1.update_every * l1.eval_every == sg.update_every * sg.eval_every == 5
    assert len(causes.methods) == 12 * 6 and causes.default_seeds == 3


def test_the_point_pmn_preset_is_fig6a_with_the_critic_as_pm_network():
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.sweep import merge_settings

    pmn, fig6a = PRESETS["point-pmn"], PRESETS["fig6a"]
    config = TrainConfig.from_dict(merge_settings(pmn.common, pmn.methods["sg-pmn"])).validate()
    base = TrainConfig.from_dict(merge_settings(fig6a.common, fig6a.methods["sg-pmm"])).validate()
    assert (config.curriculum, config.performance) == ("sg", "critic")
    assert config.selector_options["delta"] == 0.25
    assert config.trpo == base.trpo and config.task_options == base.task_options
    assert (pmn.default_seeds, pmn.default_iterations) == (2, 500)


def test_the_point_cells_preset_is_the_benchmarks_default_on_the_factor_studys_cells():
    """point-cells' one run is benchmark-point's default but for point-factors' cell size 0.5
    and its 4 evaluation rollouts a cell."""
    from dataclasses import replace

    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.sweep import merge_settings

    def config(preset: str, method: str) -> TrainConfig:
        chosen = PRESETS[preset]
        return TrainConfig.from_dict(
            merge_settings(chosen.common, chosen.methods[method])
        ).validate()

    cells = config("point-cells", "sg-pmm-u0.5-cell0.5")
    default = config("benchmark-point", "sg-pmm-u0.5")
    factor = config("point-factors", "sg-pmm-cell0.5")
    assert cells.task_options["cell_size"] == 0.5 and cells.eval_rollouts == 4
    assert cells == replace(default, task_options=factor.task_options, eval_rollouts=4)
    assert cells == replace(factor, uniform_share=0.5)


def test_runs_that_differ_only_in_map_snapshots_are_one_row(tmp_path: Path):
    """map_every changes no trained number: runs that differ only there pool as one method."""
    root = tmp_path / "snapshots"
    for seed in range(2):
        write_run(root, PERFECT, "ust", seed, (0.0, 0.2, 0.4))
        run = write_run(root, PERFECT, "sg", seed, (0.2, 0.4, 0.6))
        config = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(json.dumps(config | {"map_every": 10 + seed}))
    write_maze_report([root], tmp_path / "out")
    rows = {row["method"]: row for row in rows_of(tmp_path / "out" / "mazes.csv")}
    assert set(rows) == {"UST", "SG PMM"} and rows["SG PMM"]["seeds"] == "2"
