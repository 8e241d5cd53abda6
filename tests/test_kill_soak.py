"""A short kill soak (benchmarks/kill_soak.py): a sweep SIGKILLed a few times at random
moments, resumed each time, ends identical to an uninterrupted one, row for row."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "kill_soak.py"


def load_soak():
    spec = importlib.util.spec_from_file_location("kill_soak", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_a_sweep_killed_at_random_moments_matches_an_uninterrupted_one(tmp_path, capsys):
    # write kills aim at the files written at every row, so that three kills take one sweep
    soak = load_soak().Soak(
        kills=3,
        seed=7,
        work=tmp_path,
        iterations=15,
        max_delay=3.0,
        write_targets=("checkpoint.pt", "code.json"),
    )
    ok = soak.run()
    report = capsys.readouterr().out
    assert ok, report
    assert soak.tried == soak.survived == 3 and not soak.failures
    assert "kills survived: 3 / 3 tried" in report


def test_the_soak_sees_a_run_that_differs(tmp_path):
    """The comparison itself can fail: a run with a row duplicated or a value changed."""
    import shutil

    soak = load_soak().Soak(kills=0, seed=0, work=tmp_path, iterations=10)
    soak.make_reference()
    for edit, expected in (
        (lambda lines: lines + lines[-1:], "metrics.csv differs"),
        (lambda lines: [lines[0], lines[1].replace(",", ",9", 1), *lines[2:]], "differs"),
    ):
        copy = tmp_path / "copy"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(tmp_path / "reference", copy)
        metrics = copy / "sg" / "seed_0" / "metrics.csv"
        metrics.write_text("".join(edit(metrics.read_text().splitlines(keepends=True))))
        assert soak.compare_with_reference(tmp_path / "reference") == []
        problems = soak.compare_with_reference(copy)
        assert len(problems) == 1 and expected in problems[0] and "sg/seed_0" in problems[0]
        assert soak.check_after_kill(copy)
