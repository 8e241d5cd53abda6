"""The benchmark helpers: what they measure is the benchmarks' business, how they measure it
(with how many cores, under which names) is tested here."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
from benchutil import on_all_cores  # noqa: E402  (the suite's helpers, beside the benchmarks)


def test_on_all_cores_measures_with_every_core_and_names_its_figures(monkeypatch):
    seen = []

    def measure(cores):
        seen.append(cores)
        return {"rate": 2.0, "time": 1.5}

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert on_all_cores(measure) == {"cores": 3, "rate_all_cores": 2.0, "time_all_cores": 1.5}
    assert seen == [3]
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert on_all_cores(measure) == {} and len(seen) == 1  # one core: nothing to add


def test_the_iteration_profile_books_every_part_once(monkeypatch):
    import time

    pytest.importorskip("torch")
    from startcurriculum.errors import UserError
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.profile import (
        PARTS,
        PROFILED,
        profile_config,
        profile_training,
    )
    from startcurriculum.rl.config import TRPOConfig

    config = TrainConfig(iterations=1, trpo=TRPOConfig(batch_size=400))
    start = time.perf_counter()
    profile = profile_training(config, iterations=5, warmup=5)
    wall = time.perf_counter() - start
    assert (profile.iterations, profile.warmup) == (5, 5)
    assert set(profile.seconds) == set(PARTS)
    # exclusive timers: the parts add up to the timed iterations, never more than the wall
    assert 0 < profile.total * 5 < wall
    for part in ("rollout: policy inference", "TRPO: critic fit", "evaluation: policy inference"):
        assert profile.seconds[part] > 0, part
    assert profile.seconds["rollout: physics"] == 0.0  # the discrete maze has no simulator
    assert "| **total** |" in profile.table()
    assert profile_config("maze-point")[:2] == ("fig6a", "sg-pmm")
    for task in PROFILED:  # every profiled run exists in its preset and trains on its task
        assert profile_config(task)[2].task == task
    with pytest.raises(UserError, match="no profile for task 'nope'; valid are: maze-discrete"):
        profile_config("nope")


def test_bench_runs_the_suite_of_the_checkout_and_names_a_missing_one(tmp_path):
    """``startcurriculum bench`` runs ``benchmarks/`` as ``python benchmarks`` does; an unknown
    benchmark or a folder without a suite is one clear line."""
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "__main__.py").write_text((BENCHMARKS / "__main__.py").read_text())
    (suite / "bench_tiny.py").write_text("def run(repeats):\n    return {'repeats': repeats}\n")
    cli = [sys.executable, "-m", "startcurriculum.cli", "bench"]
    done = subprocess.run(
        [*cli, "--dir", str(suite), "--repeats", "3"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"tiny": {"repeats": 3}}
    done = subprocess.run(
        [*cli, "--dir", str(suite), "--only", "nope"], capture_output=True, text=True
    )
    assert done.returncode != 0
    assert done.stderr.strip().splitlines()[-1] == "unknown benchmark 'nope'; valid are: tiny"
    done = subprocess.run([*cli, "--dir", str(tmp_path)], capture_output=True, text=True)
    assert done.returncode != 0 and "no benchmark suite at" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_the_sb3_contrib_comparison_times_as_many_iterations_of_each(monkeypatch):
    """Each library's iterations are gaps between rollouts: as many of theirs as of ours, all
    positive, and the ratio is theirs over ours."""
    pytest.importorskip("sb3_contrib")
    import bench_sb3_trpo as bench

    monkeypatch.setattr(bench, "BATCH", 200)
    monkeypatch.setattr(bench, "WARMUP", 1)
    assert len(bench._theirs(3, seed=0)) == 3 and len(bench._ours(3, seed=0)) == 3
    figures = bench.run(repeats=4, rounds=2)
    assert figures["iterations_timed_each"] == 4
    assert figures["ours_iteration_time"] > 0 and figures["sb3_contrib_iteration_time"] > 0
    ratio = figures["sb3_contrib_iteration_time"] / figures["ours_iteration_time"]
    assert figures["sb3_contrib_ratio"] == pytest.approx(ratio)


def test_the_sliced_fit_benchmark_times_both_ways_of_the_same_fit(monkeypatch):
    pytest.importorskip("torch")
    import bench_sliced_fit as bench

    monkeypatch.setattr(bench, "FITS", {"tiny": (300, 5)})
    monkeypatch.setattr(bench, "ROWS_PER_SLICE", 64)
    figures = bench.run(repeats=2)
    assert figures["rows_per_slice"] == 64
    assert figures["tiny_one_pass_time"] > 0 and figures["tiny_sliced_time"] > 0
    ratio = figures["tiny_one_pass_time"] / figures["tiny_sliced_time"]
    assert figures["tiny_speedup"] == pytest.approx(ratio)
    with pytest.raises(ValueError, match="repeats must be positive"):
        bench.run(repeats=0)


def test_profile_options_merge_blocks_key_by_key_and_refuse_bad_settings():
    from startcurriculum.errors import UserError
    from startcurriculum.experiments.profile import profile_config, with_options

    config = profile_config("maze-point")[2]
    fast = with_options(config, '{"trpo": {"fisher_subsample": 5}, "eval_every": 10}')
    assert (fast.trpo.fisher_subsample, fast.trpo.critic_iters) == (5, config.trpo.critic_iters)
    assert fast.eval_every == 10 and fast.trpo.batch_size == config.trpo.batch_size
    # another selector starts from its own defaults, not the profiled one's settings
    other = with_options(config, '{"curriculum": "tpg"}')
    assert other.curriculum == "tpg" and "half_one_sided" not in other.selector_options
    # ... also where its block is given: the new component's settings, none of the old one's
    given = with_options(config, '{"curriculum": "tpg", "selector_options": {"temperature": 1}}')
    assert given.selector_options["temperature"] == 1
    truth = with_options(config, '{"performance": "truth", "performance_options": {}}')
    assert truth.performance == "truth" and "unvisited" not in truth.performance_options
    # another task: that task's own run settings, not the profiled task's
    maze = with_options(profile_config("key-insertion")[2], '{"task": "maze-discrete"}')
    plain = profile_config("maze-discrete")[2]
    assert (maze.update_every, maze.proposals) == (plain.update_every, plain.proposals)
    assert maze.trpo.batch_size == plain.trpo.batch_size
    for bad, message in (
        ("{x", "--options is not JSON"),
        ("[1]", "must be a JSON object"),
        ('{"nope": 1}', "no setting 'nope'; valid are: task,"),
        ('{"trpo": {"nope": 1}}', "unknown trpo keys: nope"),
        ('{"update_every": 0}', "update_every must be a positive integer, got 0"),
        ('{"uniform_share": 7}', "must be a number in [0, 1]"),
    ):
        with pytest.raises(UserError, match=re.escape(message)):
            with_options(config, bad)
