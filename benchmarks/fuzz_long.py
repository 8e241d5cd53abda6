"""The hostile-input properties of tests/fuzz_properties.py with many more cases than the suite
runs: every generated layout, config, batch, recorder call and command line either works or
ends in a one-line UserError.

    python benchmarks/fuzz_long.py --cases 100000 --seed 0

``--cases`` is the total, split evenly over the properties (``--only NAME`` for one). Prints
the cases each property ran and the time it took; exits non-zero at the first failure, with
Hypothesis's shrunk counterexample.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from hypothesis import HealthCheck, seed, settings  # noqa: E402

import fuzz_properties  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100_000, help="total cases")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", action="append", choices=sorted(fuzz_properties.PROPERTIES))
    args = parser.parse_args(argv)
    names = args.only or list(fuzz_properties.PROPERTIES)
    per_property = max(1, -(-args.cases // len(names)))  # rounded up: at least --cases
    config = settings(
        max_examples=per_property,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    total_start = time.perf_counter()
    for name in names:
        start = time.perf_counter()
        test = seed(args.seed)(config(fuzz_properties.PROPERTIES[name]))
        test()
        cases = fuzz_properties.CASES[name]
        print(f"{name}: {cases} cases passed in {time.perf_counter() - start:.0f} s", flush=True)
    if fuzz_properties.CLI_OUTCOMES:
        outcomes = ", ".join(f"{k} {v}" for k, v in fuzz_properties.CLI_OUTCOMES.most_common())
        print(f"cli outcomes: {outcomes}")
    total = sum(fuzz_properties.CASES[name] for name in names)
    print(f"total: {total} cases in {time.perf_counter() - total_start:.0f} s, no failure")
    return 0


if __name__ == "__main__":
    sys.exit(main())
