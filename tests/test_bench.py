"""The benchmark helpers: what they measure is the benchmarks' business, how they measure it
(with how many cores, under which names) is tested here."""

from __future__ import annotations

import os

from startcurriculum.bench import on_all_cores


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
