"""``startcurriculum bench``: run the benchmark modules in ``benchmarks/`` and collect figures.

Each ``benchmarks/bench_*.py`` exposes ``run(repeats) -> dict``. Timings are medians over
repeats; ratios come from measurements taken side by side in the same process.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

from startcurriculum.errors import UserError


def benchmarks_dir() -> Path:
    """The repository's ``benchmarks/`` (``STARTCURRICULUM_BENCHMARKS`` overrides)."""
    override = os.environ.get("STARTCURRICULUM_BENCHMARKS")
    candidates = [Path(override)] if override else []
    candidates += [Path(__file__).resolve().parents[2] / "benchmarks", Path.cwd() / "benchmarks"]
    for path in candidates:
        if path.is_dir():
            return path
    raise UserError(
        "no benchmarks/ directory found; run from the repository or set STARTCURRICULUM_BENCHMARKS"
    )


def discover() -> dict[str, Path]:
    return {p.stem.removeprefix("bench_"): p for p in sorted(benchmarks_dir().glob("bench_*.py"))}


def run_benchmarks(repeats: int = 10, only: list[str] | None = None) -> dict[str, Any]:
    found = discover()
    names = only or list(found)
    unknown = [n for n in names if n not in found]
    if unknown:
        raise UserError(f"unknown benchmark {unknown[0]!r}; valid are: {', '.join(found)}")
    results: dict[str, Any] = {}
    for name in names:
        spec = importlib.util.spec_from_file_location(f"_bench_{name}", found[name])
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        results[name] = module.run(repeats=repeats)
    return results
