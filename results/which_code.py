"""Which code trained a committed run? Replay its first iterations under a given source tree.

Training is deterministic for a given code, and chaotic across codes: two versions whose TRPO
differs only in float rounding part ways within the first evaluations. So a run whose first
metrics rows are reproduced exactly by a source tree was (at least at its start) trained by
code that computes the same numbers. Runs from before `code.json` existed have no other record.

    git worktree add --detach /tmp/code-X COMMIT
    .venv/bin/python results/which_code.py /tmp/code-X/src results/fig5a results/fig5b --seconds 35

prints, per run, how many rows were replayed and the first iteration that differed (``-``
when every replayed row matched, ``?`` when none was replayed). Runs with identical metrics
files (copies) are replayed once. Timing columns are ignored.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def train_args(config: dict) -> list[str]:
    args = ["--task", config["task"], "--curriculum", config["curriculum"],
            "--performance", config["performance"], "--iterations", str(config["iterations"]),
            "--seed", str(config["seed"])]  # fmt: skip
    if config.get("asymmetric"):
        args.append("--asymmetric")
    if config.get("tpg_positive_only") is False:
        args.append("--tpg-all-gains")
    return args


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def first_difference(replayed: list[dict], committed: list[dict]) -> str | None:
    for new, old in zip(replayed, committed, strict=False):
        if any(new[k] != old.get(k) for k in new if not k.endswith("_time")):
            return new["iteration"]
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a source tree's src/ directory")
    parser.add_argument("sweeps", type=Path, nargs="+", help="sweep directories")
    parser.add_argument("--seconds", type=float, default=35.0, help="replay time per run")
    args = parser.parse_args()
    if not (args.source / "startcurriculum" / "__init__.py").exists():
        print(f"error: {args.source} holds no startcurriculum package", file=sys.stderr)
        return 2
    seen: set[bytes] = set()
    env = dict(os.environ, PYTHONPATH=str(args.source.resolve()))
    for sweep in args.sweeps:
        for run in sorted(sweep.glob("*/seed_*")):
            metrics = (run / "metrics.csv").read_bytes()
            if metrics in seen:
                continue
            seen.add(metrics)
            config = json.loads((run / "config.json").read_text())
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "run"
                cmd = [shutil.which("timeout") or "timeout", str(args.seconds), sys.executable,
                       "-m", "startcurriculum.cli", "train", *train_args(config),
                       "--out", str(out), "--no-progress"]  # fmt: skip
                subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, check=False)
                replayed = rows(out / "metrics.csv") if (out / "metrics.csv").exists() else []
            differs = first_difference(replayed, rows(run / "metrics.csv")) or "-"
            if not replayed:
                differs = "? (nothing replayed: give it more --seconds)"
            print(f"{run}\treplayed rows {len(replayed)}\tfirst difference {differs}")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
