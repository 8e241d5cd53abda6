"""Command-line smoke tests and user mistakes: one clear line, non-zero exit, no traceback."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from startcurriculum.experiments.rundir import RunDirectory

TINY = "......\n.##...\n....#G\n"


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "startcurriculum.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture
def tiny_layout(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.txt"
    path.write_text(TINY)
    return path


def assert_one_line_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


@pytest.mark.parametrize("command", ["", "train", "report", "maps", "evaluate", "bench"])
def test_help(command):
    result = cli(*([command] if command else []), "--help")
    assert result.returncode == 0 and "usage:" in result.stdout


def test_train_report_maps_end_to_end(tmp_path, tiny_layout):
    out = tmp_path / "runs" / "sg"
    result = cli(
        "train", "--layout", str(tiny_layout), "--iterations", "10", "--batch-size", "300",
        "--out", str(out), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["curriculum"] == "sg" and config["performance"] == "pmm"
    header, *rows = (out / "metrics.csv").read_text().splitlines()
    columns = header.split(",")
    for name in ("iteration", "env_steps", "extra_steps", "success_rate", "train_success"):
        assert name in columns
    assert [r.split(",")[0] for r in rows] == ["5", "10"]
    assert (out / "checkpoint.pt").exists() and (out / "done.json").exists()
    assert (out / "maps" / "iter_000010.npz").exists()
    with np.load(out / "maps" / "iter_000010.npz") as snapshot:  # where the cells lie
        assert snapshot["cell_origin"].tolist() == [0.0, 0.0]
        assert snapshot["cell_size"].tolist() == [1.0, 1.0]

    maps = cli("maps", str(out), "--iteration", "10")
    assert maps.returncode == 0, maps.stderr
    assert Path(maps.stdout.strip()).exists()
    report = cli("report", str(tmp_path / "runs"))
    assert report.returncode == 0, report.stderr
    written = [Path(p) for p in report.stdout.split()]
    assert any(p.suffix == ".png" for p in written) and all(p.exists() for p in written)
    # Several directories together, finished runs only (this one is finished).
    both = cli(
        "report", str(out), str(tmp_path / "runs"), "--out", str(tmp_path / "both"),
        "--finished-only",
    )  # fmt: skip
    assert both.returncode == 0, both.stderr
    table = (tmp_path / "both" / "summary.md").read_text()
    assert "| SG PMM | 1 | 10 |" in table  # the run under both directories counts once


def test_tpg_all_gains_flag_reaches_the_config(tmp_path, tiny_layout):
    out = tmp_path / "tpg"
    result = cli(
        "train", "--layout", str(tiny_layout), "--curriculum", "tpg", "--tpg-all-gains",
        "--iterations", "5", "--batch-size", "200", "--out", str(out), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["selector_options"] == {"temperature": 0.2, "positive_only": False}


def test_existing_run_is_not_overwritten(tmp_path, tiny_layout):
    out = tmp_path / "run"
    args = ["train", "--layout", str(tiny_layout), "--iterations", "5", "--batch-size", "200"]
    assert cli(*args, "--out", str(out), "--no-progress").returncode == 0
    before = (out / "metrics.csv").read_text()
    again = cli(*args, "--out", str(out))
    assert_one_line_error(again, "already holds a run", "--resume")
    assert (out / "metrics.csv").read_text() == before
    changed = cli(*args[:-2], "--batch-size", "300", "--out", str(out), "--resume")
    assert_one_line_error(changed, "config differs", "batch_size")
    assert (out / "metrics.csv").read_text() == before


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["train", "--task", "nope", "--out", "x"], ["invalid choice: 'nope'", "maze-discrete"]),
        (
            ["train", "--curriculum", "zz", "--out", "x"],
            ["invalid choice: 'zz'", "ust", "gs", "spcrl", "tpg", "sg"],
        ),
        (["train", "--iterations", "0", "--out", "x"], ["positive integer", "0"]),
        (["train", "--iterations", "-3", "--out", "x"], ["positive integer"]),
        (["train", "--seed", "-1", "--out", "x"], ["--seed", "non-negative integer"]),
        (["train", "--sg-delta", "-1", "--out", "x"], ["delta (Δ) must be positive"]),
        (
            ["train", "--task", "maze-continuous", "--asymmetry", "1.5", "--out", "x"],
            ["asymmetry must be in (0, 1]"],
        ),
        (["train", "--asymmetric", "--out", "x"], ["--asymmetric is an option of maze-continuous"]),
        (
            ["train", "--curriculum", "ust", "--performance", "truth", "--out", "x"],
            ["ust ignores J"],
        ),
        (["train", "--curriculum", "rc", "--performance", "pmn", "--out", "x"], ["rc proposes"]),
        (
            ["train", "--curriculum", "tpg", "--tpg-temperature", "0", "--out", "x"],
            ["temperature (η) must be positive"],
        ),
        (
            ["train", "--tpg-temperature", "1", "--out", "x"],
            ["--tpg-temperature is an option of tpg, not of --curriculum sg"],
        ),
        (["train", "--proposals", "0", "--out", "x"], ["--proposals", "positive integer"]),
        (["train", "--uniform-share", "1.5", "--out", "x"], ["must be a number in [0, 1] or"]),
        (["train", "--uniform-share", "often", "--out", "x"], ["or 'adaptive', got 'often'"]),
        (
            ["train", "--curriculum", "rc", "--uniform-share", "0.5", "--out", "x"],
            ["uniform_share mixes uniform starts into a selector's", "rc is a baseline"],
        ),
        (["train", "--initial-starts", "goal", "--out", "x"], ["--initial-starts", "uniform"]),
        (
            ["train", "--curriculum", "rc", "--initial-starts", "uniform", "--out", "x"],
            ["initial_starts sets a selector's starts", "rc is a baseline"],
        ),
        (["train", "--sg-delta", "abc", "--out", "x"], ["--sg-delta", "must be a number"]),
        (["train", "--layout", "missing.txt", "--out", "x"], ["missing.txt does not exist"]),
        (["train", "--resume", "--out", "x"], ["--resume: x holds no run to continue"]),
        (["report", "nowhere"], ["nowhere is not a directory"]),
        (["report", ".", ".."], ["give --out when reporting several directories"]),
        (["maps", "nowhere"], ["no map snapshots"]),
        (["bench", "--dir", "nowhere"], ["no benchmark suite at nowhere/"]),
    ],
)
def test_user_mistakes_get_one_line(tmp_path, args, fragments):
    assert_one_line_error(cli(*args, cwd=tmp_path), *fragments)
    assert not (tmp_path / "x").exists()


def test_malformed_layout_names_the_line(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("....\n..?.\n...G\n")
    result = cli("train", "--layout", str(bad), "--out", str(tmp_path / "x"))
    assert_one_line_error(result, "line 2", "unknown character '?'")


def test_unwritable_output_directory(tmp_path, tiny_layout):
    if os.geteuid() == 0:
        target = "/proc/startcurriculum-run"  # not writable even for root
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        target = str(locked / "run")
    result = cli("train", "--layout", str(tiny_layout), "--iterations", "5", "--out", target)
    assert_one_line_error(result, "cannot write to output directory")


def test_start_inside_a_wall_is_one_line():
    from startcurriculum.envs import DiscreteMaze
    from startcurriculum.errors import UserError

    with pytest.raises(UserError) as info:
        DiscreteMaze().start_space.check_start((7, 1))
    assert str(info.value) == "start (7.0, 1.0) lies inside a wall"


@pytest.mark.parametrize("performance", ["critic", "pmn"])
def test_continuous_maze_with_network_models(tmp_path, tiny_layout, performance):
    out = tmp_path / performance
    result = cli(
        "train", "--task", "maze-continuous", "--performance", performance, "--asymmetric",
        "--layout", str(tiny_layout), "--iterations", "5", "--batch-size", "300",
        "--out", str(out), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["task_options"]["asymmetric"] is True and config["task"] == "maze-continuous"
    assert (out / "maps" / "iter_000005.npz").exists()
    assert cli("maps", str(out)).returncode == 0


def _fake_run(path: Path, seed: int, layout: str, success: float) -> None:
    """A finished run's files as the trainer writes them, without training."""
    path.mkdir(parents=True)
    config = {"task": "maze-discrete", "curriculum": "sg", "performance": "pmm", "seed": seed}
    config["task_options"] = {"layout": layout}
    (path / "config.json").write_text(json.dumps(config))
    rows = "".join(f"{t},{100 * t},0,{success}\n" for t in (0, 5, 10))
    (path / "metrics.csv").write_text("iteration,env_steps,extra_steps,success_rate\n" + rows)


def test_report_group_by_and_label(tmp_path):
    for seed in (0, 1):
        _fake_run(tmp_path / "runs" / "a" / f"seed_{seed}", seed, "a.txt", 0.25)
        _fake_run(tmp_path / "runs" / "b" / f"seed_{seed}", seed, "b.txt", 0.75)
    refused = cli("report", str(tmp_path / "runs"), "--out", str(tmp_path / "out"))
    assert_one_line_error(
        refused, "runs of SG PMM on maze-discrete differ", "--group-by task_options.layout"
    )
    grouped = cli(
        "report", str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
        "--group-by", "seed,task_options.layout",
    )  # fmt: skip
    assert_one_line_error(grouped, "cannot --group-by seed")
    grouped = cli(
        "report", str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
        "--group-by", "layout", "--label", "SG on {task_options.layout}",
    )  # fmt: skip
    assert grouped.returncode == 0, grouped.stderr
    table = (tmp_path / "out" / "summary.md").read_text()
    assert "| maze-discrete | SG on a.txt | 2 | 10 | 0.250 " in table
    assert "| maze-discrete | SG on b.txt | 2 | 10 | 0.750 " in table


@pytest.mark.parametrize(
    ("command", "shown"),
    [
        ("train", ["(default: sg)", "default: maze-discrete", "random seed (default: 0)"]),
        ("report", ["default: DIR/report", "default: by task and method only"]),
        ("maps", ["default: the latest"]),
        ("reproduce", ["parallel runs (default: 2)", "default: each run's own: 3200"]),
        ("bench", ["--repeats REPEATS", "default: 10", "--profile TASK"]),
    ],
)
def test_help_shows_defaults(command, shown):
    result = cli(command, "--help")
    assert result.returncode == 0, result.stderr
    for fragment in shown:
        assert fragment in result.stdout
    assert "(default: None)" not in result.stdout and "(default: False)" not in result.stdout


def test_report_help_prints_one_percent_sign():
    text = cli("report", "--help").stdout
    assert "with 95% bootstrap CIs" in " ".join(text.split()) and "%%" not in text


def test_reproduce_help_lists_every_preset_with_its_budget():
    from startcurriculum.experiments.presets import PRESETS, _method_list, format_duration

    text = " ".join(cli("reproduce", "--help").stdout.split())
    for name, preset in PRESETS.items():
        assert f" {name}: {' '.join(preset.description.split())}" in text
        assert f"methods: {_method_list(preset)} " in text
        seconds = preset.estimated_seconds(workers=2)
        assert seconds is not None
        budget = f"{preset.default_seeds} seeds × {preset.default_iterations} iterations"
        assert budget in text and f"about {format_duration(seconds)} with 2 workers" in text
    # fig5a: 8 methods × 5 seeds × 2000 iterations × 0.18–0.37 s (each method's measured
    # figure; ASP-RC's self-play the dearest) on 2 workers ≈ 2.7 h
    assert "about 2.7 h with 2 workers" in text
    # a preset of many variants names how many, not each one
    assert "methods: 58 method × setting variants (perfect-1-corner.ust," in text


def test_help_says_what_each_task_means_and_what_a_no_switch_turns_off():
    text = " ".join(cli("train", "--help").stdout.split())
    # a layout's character is a cell of a grid maze, a block of a MuJoCo maze
    assert "maze-discrete, maze-continuous: ASCII maze layout file" in text
    assert "maze-ant: ASCII layout file of 3 × 3 blocks" in text
    assert "--no-fall-terminates turn off (on by default): a torso height" in text
    # a run setting some task sets for itself says so
    assert (
        "(default: 5, or the task's own)" in text and "(default: 3200, or the task's own)" in text
    )


def test_no_learn_std_holds_a_gaussian_policys_noise_through_training(tmp_path):
    out = tmp_path / "fixed-std"
    result = cli(
        "train", "--task", "maze-continuous", "--curriculum", "ust", "--no-learn-std",
        "--iterations", "3", "--batch-size", "300", "--eval-rollouts", "1",
        "--out", str(out), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "config.json").read_text())["trpo"]["learn_std"] is False
    state = RunDirectory(out).load_checkpoint(purpose="read")
    assert state is not None
    assert state.state["policy"]["log_std"].tolist() == [0.0, 0.0]  # σ = 1 after 3 updates
    with (out / "metrics.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert any(float(row["kl"]) > 0 for row in rows)  # the mean did take steps
    assert len({round(float(row["entropy"]), 6) for row in rows}) == 1  # σ did not
    resumed = cli(
        "train", "--task", "maze-continuous", "--curriculum", "ust", "--no-learn-std",
        "--iterations", "4", "--batch-size", "300", "--eval-rollouts", "1",
        "--out", str(out), "--resume", "--no-progress",
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    state = RunDirectory(out).load_checkpoint(purpose="read")
    assert state is not None and state.state["iteration"] == 4
    assert state.state["policy"]["log_std"].tolist() == [0.0, 0.0]  # still, after resuming
