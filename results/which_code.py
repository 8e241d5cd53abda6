"""Which code trained a committed run? Replay its first iterations under a given source tree.

Training is deterministic for a given code, and chaotic across codes: two versions whose TRPO
differs only in float rounding part ways within the first evaluations. So a run whose first
metrics rows are reproduced exactly by a source tree was (at least at its start) trained by
code that computes the same numbers. Runs from before `code.json` existed have no other record.
The replay trains the run's own `config.json` with the source tree's `train`.

    git worktree add --detach /tmp/code-X COMMIT
    .venv/bin/python results/which_code.py /tmp/code-X/src results/fig5a results/fig5b --seconds 35

prints, per run, how many rows were replayed and the first iteration that differed (``-``
when every replayed row matched, ``?`` when none was replayed). Runs with identical metrics
files (copies) are replayed once. Timing columns are ignored.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from startcurriculum.experiments.rundir import RunDirectory

#: run in the replayed source tree: train the run's own saved config into a fresh directory
REPLAY = """
import sys
from pathlib import Path
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.train import train
train(TrainConfig.load(Path(sys.argv[1])), sys.argv[2])
"""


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
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "run"
                cmd = [sys.executable, "-c", REPLAY, str(run.resolve() / "config.json"), str(out)]
                # A timeout is the usual end: the replay only needs its first rows.
                with contextlib.suppress(subprocess.TimeoutExpired):
                    subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, timeout=args.seconds)
                # read_metrics drops a row cut short by the kill
                replayed = RunDirectory(out).read_metrics()
            differs = first_difference(replayed, RunDirectory(run).read_metrics()) or "-"
            if not replayed:
                differs = "? (nothing replayed: give it more --seconds)"
            print(f"{run}\treplayed rows {len(replayed)}\tfirst difference {differs}")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
