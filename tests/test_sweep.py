"""Presets and sweeps: a sweep killed part-way continues with --resume, keeping finished runs."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from startcurriculum.errors import UserError
from startcurriculum.experiments.presets import PRESETS, get_preset
from startcurriculum.experiments.sweep import LOG, SweepError, plan, run_sweep

LAYOUT = "......\n.##...\n....#G\n"


def test_presets_are_the_papers_grids(tmp_path):
    fig2a = plan(get_preset("fig2a"), seeds=2, iterations=10, out=tmp_path)
    assert len(fig2a) == 10
    methods = {(job.config.curriculum, job.config.performance) for job in fig2a}
    assert methods == {
        ("ust", "pmm"), ("gs", "truth"), ("spcrl", "truth"), ("tpg", "truth"), ("sg", "truth"),
    }  # fmt: skip
    fig2b = plan(get_preset("fig2b"), seeds=1, iterations=10, out=tmp_path)
    assert {job.config.performance for job in fig2b} == {"truth", "pmm", "visited"}
    assert fig2b[0].path == tmp_path / "sg" / "seed_0"
    assert {job.config.iterations for job in fig2b} == {10}
    gains = plan(get_preset("tpg-gains"), seeds=1, iterations=10, out=tmp_path)
    assert [job.config.selector_options["positive_only"] for job in gains] == [True, False]
    assert {job.config.task for job in gains} == {"maze-continuous"}
    with pytest.raises(UserError, match="valid are: " + ", ".join(PRESETS)):
        get_preset("fig9")


def cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "startcurriculum.cli", *args]


@pytest.mark.slow
def test_killed_sweep_resumes_and_keeps_finished_runs(tmp_path):
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    args = [
        "reproduce", "fig2b", "--seeds", "2", "--iterations", "30", "--batch-size", "300",
        "--layout", str(layout), "--workers", "2", "--out", str(out), "--no-progress",
    ]  # fmt: skip
    process = subprocess.Popen(cli(*args), start_new_session=True, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while not list(out.glob("*/seed_*/done.json")):
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)  # the sweep and its workers
    process.wait()
    finished = {p.parent: p.stat().st_mtime_ns for p in out.glob("*/seed_*/done.json")}
    assert 1 <= len(finished) < 6

    again = subprocess.run(cli(*args), capture_output=True, text=True)
    assert again.returncode != 0 and "--resume" in again.stderr

    resumed = subprocess.run(cli(*args, "--resume"), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    runs = sorted(out.glob("*/seed_*"))
    assert len(runs) == 6
    for run in runs:
        assert (run / "done.json").exists()
        iterations = [line.split(",")[0] for line in (run / "metrics.csv").read_text().split()]
        assert iterations == ["iteration", "5", "10", "15", "20", "25", "30"]
    for run, mtime in finished.items():
        assert (run / "done.json").stat().st_mtime_ns == mtime  # finished runs untouched
    summary = (out / "report" / "summary.md").read_text()
    assert (
        "last swept with 2 seeds × 30 iterations per method (the paper: 10 seeds × 5000" in summary
    )
    assert json.loads((out / "sweep.json").read_text())["overrides"]["task_options"][
        "layout"
    ] == str(layout)


def _small_long_sweep(tmp_path):
    """`long` (UST and SG PMM) on a tiny maze with small batches, trained for 5 iterations of
    seed 0 into ``tmp_path/sweep``: (preset, out, the overrides)."""
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    preset = get_preset("long")
    run_sweep(preset, out, seeds=1, iterations=5, workers=1, **small)
    return preset, out, small


def test_resuming_a_sweep_with_other_settings_is_refused(tmp_path):
    preset, out, small = _small_long_sweep(tmp_path)
    assert len(list(out.glob("*/seed_0/done.json"))) == 2
    with pytest.raises(UserError, match="finished run .* differs in iterations"):
        run_sweep(preset, out, seeds=1, iterations=10, workers=1, resume=True, **small)
    assert json.loads((out / "sweep.json").read_text())["iterations"] == 5


def test_a_second_writer_into_the_same_sweep_or_run_is_refused_and_touches_nothing(tmp_path):
    from startcurriculum.experiments.rundir import RunDirectory

    preset, out, small = _small_long_sweep(tmp_path)
    before = {path: path.read_bytes() for path in out.rglob("*") if path.is_file()}
    # a process that holds the sweep's directory (another `reproduce --out` here): refused in
    # one line, nothing written
    held = r"sweep is in use by another process \(pid \d+\)"
    with RunDirectory(out).lock(), pytest.raises(UserError, match=held):
        run_sweep(preset, out, seeds=2, iterations=5, workers=1, resume=True, **small)
    assert {path: path.read_bytes() for path in out.rglob("*") if path.is_file()} == before
    # one that holds a run (another `train --out` there): that run fails in one line and is
    # left alone, the others train
    run = RunDirectory(out / "ust" / "seed_1")
    with run.lock(), pytest.raises(UserError, match="seed_1 is in use by another process"):
        run_sweep(preset, out, seeds=2, iterations=5, workers=1, resume=True, **small)
    assert not run.holds_run() and (out / "sg-pmm" / "seed_1" / "done.json").exists()
    # released, the same command trains it
    run_sweep(preset, out, seeds=2, iterations=5, workers=1, resume=True, **small)
    assert run.complete


class CountingExecutor(ThreadPoolExecutor):
    """A thread pool that counts what the sweep submits to it."""

    def __init__(self) -> None:
        super().__init__(max_workers=2)
        self.submitted: list[str] = []

    def submit(self, fn, /, *args, **kwargs):
        self.submitted.append(str(args[0].path))
        return super().submit(fn, *args, **kwargs)


def test_a_failing_run_is_logged_and_the_others_finish(tmp_path, monkeypatch):
    import startcurriculum.experiments.train as train_module

    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    real_train = train_module.train

    def train(config, path, resume=False):
        if path.parent.name == "sg-pmm":
            raise ZeroDivisionError("injected failure")
        return real_train(config, path, resume=resume)

    monkeypatch.setattr(train_module, "train", train)
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    with CountingExecutor() as executor:
        with pytest.raises(SweepError, match="2 of 4 run\\(s\\) failed") as info:
            run_sweep(get_preset("long"), out, seeds=2, iterations=5, executor=executor, **small)
        assert sorted(executor.submitted) == sorted(
            str(out / method / f"seed_{seed}") for method in ("ust", "sg-pmm") for seed in (0, 1)
        )
    assert str(out / LOG) in str(info.value)
    assert "injected failure" in str(info.value.__cause__)  # the worker's traceback, chained
    # the other runs finished, including the failing method's other seed
    assert sorted(p.parent.name for p in out.glob("*/seed_*/done.json")) == ["seed_0", "seed_1"]
    assert not list((out / "sg-pmm").glob("seed_*/done.json"))
    log = (out / LOG).read_text()
    for seed in (0, 1):
        assert f"FAILED {out / 'sg-pmm' / f'seed_{seed}'} (ZeroDivisionError" in log
        assert f"finished {out / 'ust' / f'seed_{seed}'}" in log
    assert log.count("Traceback (most recent call last)") == 2
    assert 'raise ZeroDivisionError("injected failure")' in log  # the worker's own frame


def test_failure_in_a_worker_process_keeps_its_traceback(tmp_path):
    # The default executor is a process pool: a run whose directory holds a broken config
    # fails in its worker (a user error), and its traceback crosses back as text.
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    broken = out / "ust" / "seed_0"
    broken.mkdir(parents=True)
    (broken / "config.json").write_text("{not json")
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    with pytest.raises(UserError, match=f"1 of 2 run\\(s\\) failed, first {broken}: UserError"):
        run_sweep(get_preset("long"), out, seeds=1, iterations=5, workers=2, resume=True, **small)
    assert (out / "sg-pmm" / "seed_0" / "done.json").exists()
    log = (out / LOG).read_text()
    assert f"FAILED {broken} (UserError" in log
    # frames from inside the worker: the trainer's resume check and the config loader
    assert "experiments/train.py" in log and "in load" in log
    assert "is not a valid run configuration" in log
    # the log is appended to: a second attempt adds entries below the first
    with pytest.raises(UserError):
        run_sweep(get_preset("long"), out, seeds=1, iterations=5, workers=1, resume=True, **small)
    again = (out / LOG).read_text()
    assert again.startswith(log) and again.count(f"FAILED {broken}") == 2


def test_time_estimates_come_from_the_measured_table_of_every_presets_task():
    # SECONDS_PER_ITERATION is read from experiments/timings.json, which the repository's
    # results/timings.py writes from the committed runs (its --check says if it is current)
    from startcurriculum.experiments.presets import (
        SECONDS_PER_ITERATION,
        SECONDS_PER_ITERATION_BY_MODEL,
        iteration_seconds,
    )

    assert {task for preset in PRESETS.values() for task in preset.tasks} <= set(
        SECONDS_PER_ITERATION
    )
    assert all(seconds > 0 for seconds in SECONDS_PER_ITERATION.values())
    # the estimate of a sweep is runs × iterations × each run's figure over the workers
    fig3 = get_preset("fig3")
    rates = [
        iteration_seconds("maze-continuous", settings.get("performance"))
        for settings in fig3.methods.values()
    ]
    assert fig3.estimated_seconds(seeds=2, iterations=100, workers=3) == pytest.approx(
        2 * 100 * sum(rates) / 3
    )
    assert fig3.estimated_seconds(seeds=1, iterations=100, workers=8) == pytest.approx(
        100 * sum(rates) / 3  # 3 runs keep 3 workers busy
    )
    # a PM model measured on its own (the discrete maze's ground-truth map pays its rollouts)
    # has its own figure, and an unmeasured one falls back to the task's
    truth = SECONDS_PER_ITERATION_BY_MODEL["maze-discrete"]["truth"]
    assert iteration_seconds("maze-discrete", "truth") == truth
    assert truth > SECONDS_PER_ITERATION_BY_MODEL["maze-discrete"]["pmm"]
    assert iteration_seconds("maze-discrete", "nope") == SECONDS_PER_ITERATION["maze-discrete"]
    assert iteration_seconds("nope") is None
    # a baseline has its own figure where measured (whatever its side map), else the task's
    from startcurriculum.experiments.presets import SECONDS_PER_ITERATION_BY_BASELINE

    rc = SECONDS_PER_ITERATION_BY_BASELINE["maze-continuous"]["rc"]
    assert iteration_seconds("maze-continuous", "pmm", "rc") == rc
    assert iteration_seconds("maze-ant", "pmm", "rc") == SECONDS_PER_ITERATION["maze-ant"]


def test_only_trains_the_named_methods_and_leaves_the_others(tmp_path):
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    preset = get_preset("long")
    with pytest.raises(UserError, match="has no method sg; valid are: ust, sg-pmm"):
        run_sweep(preset, out, seeds=1, iterations=5, workers=1, only=["sg"], **small)
    assert not out.exists()  # refused before anything is written
    jobs = run_sweep(preset, out, seeds=1, iterations=5, workers=1, only=["sg-pmm"], **small)
    assert [job.method for job in jobs] == ["sg-pmm"]
    assert (out / "sg-pmm" / "seed_0" / "done.json").exists()
    assert not (out / "ust").exists()
    assert "sweep long (methods sg-pmm): 1 of 1 runs to train" in (out / LOG).read_text()
    # the rest of the grid, later, into the same directory; the finished run is kept
    kept = (out / "sg-pmm" / "seed_0" / "done.json").stat().st_mtime_ns
    jobs = run_sweep(preset, out, seeds=1, iterations=5, workers=1, resume=True, **small)
    assert len(jobs) == 2 and (out / "ust" / "seed_0" / "done.json").exists()
    assert (out / "sg-pmm" / "seed_0" / "done.json").stat().st_mtime_ns == kept


def test_a_sweep_states_its_cost_before_it_starts(tmp_path):
    """Core-hours in all and per task (a task and its layout) from the measured seconds per
    iteration, and the wall-clock time on the workers; announced and logged before a run."""
    from startcurriculum.experiments.presets import iteration_seconds
    from startcurriculum.experiments.sweep import plan, sweep_cost

    jobs = plan(get_preset("benchmark-test"), 5, 1000, tmp_path / "plan")  # 13 mazes × 3
    # each run's share from its task's and PM model's figure, the same on every maze
    maze = [job for job in jobs if job.config.task_options == jobs[0].config.task_options]
    hours = sum(
        1000 * iteration_seconds(j.config.task, j.config.performance, j.config.curriculum)
        for j in maze
    )
    hours /= 15 * 3600
    line = sweep_cost(jobs, workers=2)
    assert line is not None
    found = re.match(
        r"cost: ([0-9.]+) core-hours for 195 runs on 13 tasks \(([0-9.]+) core-hours per task\)",
        line,
    )
    assert found is not None and "with 2 workers" in line, line
    # printed to 1 and 2 decimals; a sum of equal shares may round to either side of a half
    assert abs(float(found.group(1)) - 195 * hours) <= 0.05 + 1e-9
    assert abs(float(found.group(2)) - 15 * hours) <= 0.005 + 1e-9
    one = sweep_cost(maze, workers=2)
    assert one is not None and one.startswith("cost: ") and "on 1 task, about" in one, one
    assert sweep_cost([]) is None
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    heard: list[str] = []
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    run_sweep(
        get_preset("long"), tmp_path / "sweep", seeds=1, iterations=5, workers=1,
        announce=heard.append, **small,
    )  # fmt: skip
    assert len(heard) == 1 and heard[0].startswith("cost: ") and "2 runs on 1 task" in heard[0]
    assert heard[0] in (tmp_path / "sweep" / "sweep.log").read_text()


def test_reproduce_carries_the_opt_in_speed_settings_into_every_run(tmp_path):
    from startcurriculum.cli import main

    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "fast"
    code = main([
        "reproduce", "long", "--seeds", "1", "--iterations", "10", "--batch-size", "200",
        "--layout", str(layout), "--workers", "1", "--out", str(out), "--no-progress",
        "--fisher-subsample", "5", "--critic-iters", "3", "--eval-every", "2",
    ])  # fmt: skip
    assert code == 0
    runs = sorted(out.glob("*/seed_0"))
    assert len(runs) == 2
    for run in runs:
        config = json.loads((run / "config.json").read_text())
        trpo = config["trpo"]
        assert (trpo["fisher_subsample"], trpo["critic_iters"], trpo["batch_size"]) == (5, 3, 200)
        assert config["eval_every"] == 2
        rows = (run / "metrics.csv").read_text().split()
        assert [row.split(",")[0] for row in rows] == ["iteration", "10"]  # every 2nd update


def test_a_bad_opt_in_setting_is_one_clear_error(tmp_path):
    done = subprocess.run(
        cli("reproduce", "long", "--out", str(tmp_path / "s"), "--critic-iters", "0"),
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and not (tmp_path / "s").exists()
    assert "--critic-iters" in done.stderr and "positive" in done.stderr
