"""A training iteration as a run pays it (evaluation, PM fit and checkpoints included), under
two source trees side by side, in alternating rounds.

Each round trains the same iterations under tree A, then under tree B, each in a fresh
subprocess and a scratch copy of the run: either a run directory resumed from its checkpoint
(``--run DIR``: a run in the middle of training, as the campaign's are) or a preset's config from
scratch (``--preset NAME --method M``). The figure is the wall time of the iterations trained
(``wall_time`` of the last metrics row minus that of the row before them) per iteration; the
medians over rounds and their ratio are printed.

    git worktree add --detach /tmp/base-wt 0b491ca
    PYTHONPATH=src python benchmarks/compare_iteration.py /tmp/base-wt/src src \\
        --run results/fig6a-1500/ust/seed_0 --iterations 10 --rounds 2

``--b-options JSON`` changes B's config (nested blocks such as ``trpo`` key by key), so one
tree can be compared with itself under other settings (the opt-in speed settings):

    PYTHONPATH=src python benchmarks/compare_iteration.py src src --preset fig3 \\
        --method sg-pmm --iterations 40 --b-options '{"trpo": {"critic_iters": 5}}'
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

#: run in a source tree: resume the run in argv[1] (or start the preset run argv[4], argv[5])
#: and train argv[2] more iterations; each tree writes its own config layout
TRAIN = """
import json, sys
from pathlib import Path
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.train import train
out, more = Path(sys.argv[1]), int(sys.argv[2])
start = int(sys.argv[3])
options = json.loads(sys.argv[4])
if len(sys.argv) > 5:
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import plan
    (job,) = [j for j in plan(get_preset(sys.argv[5]), 1, 1, out) if j.method == sys.argv[6]]
    out.mkdir(parents=True, exist_ok=True)
    job.config.save(out / "config.json")
data = json.loads((out / "config.json").read_text())
data["iterations"] = start + more  # the run's saved length too: a resume, not an extension
for key, value in options.items():
    if isinstance(value, dict):
        data[key] = {**(data.get(key) or {}), **value}
    else:
        data[key] = value
(out / "config.json").write_text(json.dumps(data))
train(TrainConfig.from_dict(data), out, resume=start > 0, overwrite=start == 0)
"""


def wall_times(metrics: Path) -> dict[int, float]:
    with metrics.open(newline="") as handle:
        return {int(row["iteration"]): float(row["wall_time"]) for row in csv.DictReader(handle)}


def checkpoint_iteration(run: Path) -> int:
    times = wall_times(run / "metrics.csv")
    return max(times) if times else 0


def one_round(
    source: Path, template: Path | None, preset: list[str], iterations: int, options: str = "{}"
) -> float:
    with tempfile.TemporaryDirectory() as scratch:
        run = Path(scratch) / "run"
        start = 0
        if template is not None:
            ignore = shutil.ignore_patterns("maps", ".lock", "*.prev.pt")
            shutil.copytree(template, run, ignore=ignore)
            start = checkpoint_iteration(run)
        env = dict(os.environ, PYTHONPATH=str(source.resolve()))
        command = [sys.executable, "-c", TRAIN, str(run), str(iterations), str(start), options]
        command += preset
        done = subprocess.run(command, env=env, capture_output=True, text=True)
        if done.returncode:
            raise SystemExit(f"training under {source} failed:\n{done.stderr[-3000:]}")
        times = wall_times(run / "metrics.csv")
        before = times.get(start, 0.0)
        return (times[max(times)] - before) / (max(times) - start)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source_a", type=Path, help="a source tree's src/ (the baseline)")
    parser.add_argument("source_b", type=Path, help="another source tree's src/")
    parser.add_argument("--run", type=Path, help="a run directory to resume from its checkpoint")
    parser.add_argument("--preset", help="or a preset's config, trained from scratch")
    parser.add_argument("--method", help="the preset's method")
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument(
        "--b-options", default="{}", help="JSON merged into B's config (blocks key by key)"
    )
    args = parser.parse_args()
    json.loads(args.b_options)  # a bad JSON fails here, before any training
    preset = [] if args.run is not None else [args.preset, args.method]
    a, b = [], []
    for _ in range(args.rounds):
        a.append(one_round(args.source_a, args.run, preset, args.iterations))
        b.append(one_round(args.source_b, args.run, preset, args.iterations, args.b_options))
        print(f"round: A {a[-1]:.3f} s, B {b[-1]:.3f} s per iteration", flush=True)
    median_a, median_b = statistics.median(a), statistics.median(b)
    print(
        f"{args.run or f'{args.preset} {args.method}'}: A {median_a:.3f} s, B {median_b:.3f} s "
        f"per iteration (medians of {args.rounds}); A / B = {median_a / median_b:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
