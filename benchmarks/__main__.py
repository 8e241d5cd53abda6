"""Run the benchmarks beside this file and print their figures as JSON.

``python benchmarks [--repeats N] [--only NAME ...]`` from a checkout, or
``startcurriculum bench``, which runs this. Each ``bench_NAME.py`` here exposes
``run(repeats) -> dict``; timings are medians over repeats, and ratios come from measurements
taken side by side in the same process.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def discover() -> list[str]:
    """The benchmarks' names: ``bench_NAME.py`` beside this file, sorted."""
    return [p.stem.removeprefix("bench_") for p in sorted(HERE.glob("bench_*.py"))]


def run_benchmarks(repeats: int = 10, only: list[str] | None = None) -> dict[str, object]:
    """Each named benchmark's ``run(repeats)`` (all of them by default), by name."""
    found = discover()
    names = only or found
    unknown = [n for n in names if n not in found]
    if unknown:
        raise SystemExit(f"unknown benchmark {unknown[0]!r}; valid are: {', '.join(found)}")
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    return {name: importlib.import_module(f"bench_{name}").run(repeats=repeats) for name in names}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python benchmarks", description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=10, help="repeats per figure (median)")
    parser.add_argument("--only", action="append", default=None, help="benchmark name(s)")
    args = parser.parse_args(argv)
    if args.repeats <= 0:
        parser.error(f"--repeats must be positive, got {args.repeats}")
    print(json.dumps(run_benchmarks(repeats=args.repeats, only=args.only), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
