"""A 4-run tiny sweep on Ray against the local process pool, both with 2 workers.

    python benchmarks/ray_vs_local.py [--iterations 30] [--batch-size 200]

Runs ``startcurriculum reproduce long --seeds 2`` (UST and SG PMM × 2 seeds on a 3-row maze)
once per backend, each in its own process, and prints JSON: each backend's whole command wall
time (Ray's start included), the sweep's own time from its log, and the summed per-run
seconds; then Ray's overhead over the local pool. Not a ``bench_*`` module: ``startcurriculum
bench`` leaves it out, since it needs Ray and takes a minute.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

LAYOUT = "......\n.##...\n....#G\n"
_STAMP = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d) UTC\]")
_FINISHED = re.compile(r"finished .* in ([0-9.]+) s$")


def sweep(backend: str, out: Path, layout: Path, iterations: int, batch: int) -> dict[str, float]:
    command = [
        sys.executable, "-m", "startcurriculum.cli", "reproduce", "long", "--seeds", "2",
        "--iterations", str(iterations), "--batch-size", str(batch), "--layout", str(layout),
        "--workers", "2", "--no-progress", "--out", str(out), "--backend", backend,
    ]  # fmt: skip
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    wall = time.perf_counter() - start
    lines = (out / "sweep.log").read_text().splitlines()
    stamps = [datetime.fromisoformat(m.group(1)) for line in lines if (m := _STAMP.match(line))]
    runs = [float(m.group(1)) for line in lines if (m := _FINISHED.search(line))]
    return {
        "command_wall_s": round(wall, 2),
        "sweep_log_span_s": (stamps[-1] - stamps[0]).total_seconds(),
        "runs": len(runs),
        "summed_run_s": round(sum(runs), 2),
        "mean_run_s": round(sum(runs) / len(runs), 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=30)
    parser.add_argument("--batch-size", type=int, default=200)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        layout = Path(tmp) / "maze.txt"
        layout.write_text(LAYOUT)
        results = {
            backend: sweep(backend, Path(tmp) / backend, layout, args.iterations, args.batch_size)
            for backend in ("local", "ray")
        }
    local, ray = results["local"], results["ray"]
    results["ray_over_local"] = {
        "command_wall_ratio": round(ray["command_wall_s"] / local["command_wall_s"], 2),
        "extra_s_per_run": round((ray["command_wall_s"] - local["command_wall_s"]) / 4, 2),
        # ideal time with 2 workers is the summed run time / 2
        "local_efficiency": round(local["summed_run_s"] / 2 / local["command_wall_s"], 2),
        "ray_efficiency": round(ray["summed_run_s"] / 2 / ray["command_wall_s"], 2),
    }
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
