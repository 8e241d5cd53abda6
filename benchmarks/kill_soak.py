"""Kill soak: SIGKILL a small sweep at random moments, resume it each time, and check that every
run ends up identical, row for row, to an uninterrupted reference sweep.

    python benchmarks/kill_soak.py --kills 100 --seed 0

The sweep is ``startcurriculum reproduce fig2b`` (three SG runs on a 6 × 3 discrete maze, one
worker, so that the kills land in training, checkpoint writes, metric appends, map snapshots and
the sweep's own bookkeeping and report alike). Each kill is one of three kinds, drawn at random:

- ``delay``: after a random delay from the start of the process;
- ``write``: as soon as the temporary file (``.NAME.*.tmp``) of an atomic write of a file drawn
  at random (checkpoint, map snapshot, config, code.json, done.json, a metrics rewrite,
  sweep.json) is seen, i.e. while that write is in progress;
- ``row``: as soon as a ``metrics.csv`` grows, i.e. between a row and its checkpoint.

After every kill the run directories are checked (each complete metrics row equals the
reference's row at that place; no iteration twice) and the sweep is started again with
``--resume``. When a sweep finishes, its runs are compared with the reference (metrics rows
without the timing columns, map snapshots, done.json's iterations and success rate) and a new
sweep begins in a fresh directory, until ``--kills`` kills have been sent. A kill is
*survived* when the check after it passes, the resume after it does not fail, and the sweep it
belongs to ends identical to the reference.

The timing columns, the only ones that legitimately differ between two runs with one seed, are
those whose name ends in ``_time`` (iteration, rollout, update, curriculum, evaluation and wall
time); every other column is compared exactly as written.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

LAYOUT = "......\n.##...\n....#G\n"
PRESET = "fig2b"
KINDS = ("delay", "write", "row")
#: what a "write" kill waits for: the temporary file of an atomic write of one of these
WRITE_TARGETS = (
    *("checkpoint.pt",) * 4,
    *("iter_",) * 3,  # a map snapshot
    "code.json",
    "config.json",
    "done.json",
    "metrics.csv",  # the rewrite of a resume's truncation
    "sweep.json",
)


def is_timing(column: str) -> bool:
    return column.endswith("_time")


def complete_rows(path: Path) -> list[dict[str, str]]:
    """The complete rows of a metrics.csv (a half-written last line left out), timing dropped."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return []
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    reader = csv.DictReader(io.StringIO("".join(lines)))
    return [{k: v for k, v in row.items() if not is_timing(k)} for row in reader]


def _target(stem: str) -> str:
    """The kind of file an atomic write's temporary name belongs to."""
    if stem.startswith("iter_"):
        return "in a map snapshot write"
    return f"in a {stem} write"


def _temporary_files(sweep: Path) -> set[Path]:
    """Temporary files of atomic writes in progress (or left by a kill), found by scanning
    only the directories a sweep writes in, so that polling stays cheap."""
    found = set()
    directories = [sweep]
    for method in _subdirectories(sweep):
        for run in _subdirectories(method):
            directories += [run, run / "maps"]
    for directory in directories:
        with contextlib.suppress(FileNotFoundError, NotADirectoryError):
            for entry in os.scandir(directory):
                if entry.name.startswith(".") and entry.name.endswith(".tmp"):
                    found.add(Path(entry.path))
    return found


def _subdirectories(directory: Path) -> list[Path]:
    try:
        return [Path(e.path) for e in os.scandir(directory) if e.is_dir() and e.name != "maps"]
    except (FileNotFoundError, NotADirectoryError):
        return []


def run_dirs(sweep: Path) -> list[Path]:
    return sorted(path for path in sweep.glob("*/seed_*") if path.is_dir())


@dataclass
class Soak:
    kills: int
    seed: int
    work: Path
    iterations: int = 30
    batch_size: int = 100
    max_delay: float = 4.0
    python: str = sys.executable
    verbose: bool = False
    write_targets: tuple[str, ...] = WRITE_TARGETS
    rng: random.Random = field(init=False)
    reference: dict[str, dict] = field(init=False, default_factory=dict)
    tried: int = 0
    survived: int = 0
    by_kind: dict[str, int] = field(init=False, default_factory=lambda: dict.fromkeys(KINDS, 0))
    failures: list[str] = field(init=False, default_factory=list)
    #: where the targeted kills landed: the file being written, or just after a row
    landed: Counter = field(init=False, default_factory=Counter)

    def __post_init__(self) -> None:
        import startcurriculum

        self.rng = random.Random(self.seed)
        self.layout = self.work / "maze.txt"
        # the children run the same startcurriculum as this process, wherever it was found
        source = str(Path(startcurriculum.__file__).resolve().parents[1])
        path = os.environ.get("PYTHONPATH", "")
        self.env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (source, path) if p)}

    def command(self, out: Path, resume: bool) -> list[str]:
        return [
            self.python, "-m", "startcurriculum.cli", "reproduce", PRESET,
            "--seeds", "1", "--iterations", str(self.iterations),
            "--batch-size", str(self.batch_size), "--layout", str(self.layout),
            "--workers", "1", "--out", str(out), "--no-progress",
            *(["--resume"] if resume else []),
        ]  # fmt: skip

    # -- the reference ----------------------------------------------------------------------
    def make_reference(self) -> None:
        self.work.mkdir(parents=True, exist_ok=True)
        self.layout.write_text(LAYOUT)
        out = self.work / "reference"
        shutil.rmtree(out, ignore_errors=True)
        done = subprocess.run(
            self.command(out, False), capture_output=True, text=True, env=self.env
        )
        if done.returncode != 0:
            raise SystemExit(f"the reference sweep failed:\n{done.stderr}")
        for run in run_dirs(out):
            self.reference[self.key(run)] = self.snapshot(run)
        if len(self.reference) != 3:
            raise SystemExit(f"expected 3 reference runs, found {sorted(self.reference)}")

    @staticmethod
    def key(run: Path) -> str:
        return f"{run.parent.name}/{run.name}"

    @staticmethod
    def snapshot(run: Path) -> dict:
        """What must match the reference: rows, map arrays, done.json's non-timing facts."""
        maps = {}
        for path in sorted((run / "maps").glob("iter_*.npz")):
            with np.load(path, allow_pickle=False) as data:
                maps[path.name] = {name: data[name].copy() for name in data.files}
        done = json.loads((run / "done.json").read_text())
        return {
            "rows": complete_rows(run / "metrics.csv"),
            "maps": maps,
            "done": {k: v for k, v in done.items() if not is_timing(k)},
        }

    # -- checks -----------------------------------------------------------------------------
    def check_after_kill(self, sweep: Path) -> list[str]:
        """What is wrong in the sweep's run directories right after a kill (empty: nothing)."""
        from startcurriculum.errors import UserError
        from startcurriculum.experiments.rundir import RunDirectory

        problems = []
        for run in run_dirs(sweep):
            key = self.key(run)
            rows = complete_rows(run / "metrics.csv")
            expected = self.reference[key]["rows"]
            if rows != expected[: len(rows)]:
                problems.append(f"{key}: metrics rows differ from the reference's first rows")
            iterations = [row["iteration"] for row in rows]
            if len(set(iterations)) != len(iterations):
                problems.append(f"{key}: an iteration appears twice in metrics.csv")
            try:
                RunDirectory(run).load_checkpoint(max_rows=len(rows))
            except UserError as exc:
                problems.append(f"{key}: {exc}")
        return problems

    def compare_with_reference(self, sweep: Path) -> list[str]:
        problems = []
        runs = {self.key(run): run for run in run_dirs(sweep)}
        if sorted(runs) != sorted(self.reference):
            return [f"runs {sorted(runs)} instead of {sorted(self.reference)}"]
        for key, run in runs.items():
            got, expected = self.snapshot(run), self.reference[key]
            if got["rows"] != expected["rows"]:
                problems.append(
                    f"{key}: metrics.csv differs ({len(got['rows'])} rows, reference "
                    f"{len(expected['rows'])})"
                )
            if got["maps"].keys() != expected["maps"].keys() or any(
                got["maps"][name].keys() != arrays.keys()
                or any(not np.array_equal(got["maps"][name][a], arrays[a]) for a in arrays)
                for name, arrays in expected["maps"].items()
            ):
                problems.append(f"{key}: map snapshots differ")
            if got["done"] != expected["done"]:
                problems.append(f"{key}: done.json differs: {got['done']} vs {expected['done']}")
        return problems

    # -- killing ----------------------------------------------------------------------------
    def wait_and_kill(self, process: subprocess.Popen, sweep: Path, kind: str) -> bool:
        """Kill ``process`` at a moment of ``kind``; False if it ended first."""
        started = time.monotonic()
        deadline = started + (self.rng.uniform(0.0, self.max_delay) if kind == "delay" else 60)
        sizes = self.metrics_sizes(sweep)
        # a leftover of an earlier kill is not a write in progress (resumes remove them)
        stale = _temporary_files(sweep)
        # the file whose write to land in, weighted towards the frequent and the large
        target = self.rng.choice(self.write_targets)
        while time.monotonic() < deadline:
            if process.poll() is not None:
                return False
            if kind == "write":
                # ".checkpoint.pt.abc123.tmp" -> "checkpoint.pt"
                names = {p.name[1:].rsplit(".", 2)[0] for p in _temporary_files(sweep) - stale}
                hit = sorted(name for name in names if name.startswith(target))
                if hit:
                    self.landed[_target(hit[0])] += 1
                    break
            if kind == "row":
                now = self.metrics_sizes(sweep)
                if any(now.get(path, 0) > size for path, size in sizes.items()) or (
                    now.keys() - sizes.keys()
                ):
                    self.landed["just after a metrics row"] += 1
                    break
                sizes = now
            time.sleep(0.0005 if kind != "delay" else 0.005)
        if process.poll() is not None:
            return False
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        return True

    @staticmethod
    def metrics_sizes(sweep: Path) -> dict[Path, int]:
        sizes = {}
        for path in sweep.glob("*/seed_*/metrics.csv"):
            with contextlib.suppress(FileNotFoundError):
                sizes[path] = path.stat().st_size
        return sizes

    def one_sweep(self, number: int) -> None:
        """Kill and resume one sweep until it finishes (or the kills run out), then compare."""
        sweep = self.work / f"sweep_{number:03d}"
        shutil.rmtree(sweep, ignore_errors=True)
        kills_here: list[bool] = []  # per kill: its check and the resume after it passed
        resume = False
        while True:
            process = subprocess.Popen(
                self.command(sweep, resume),
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                start_new_session=True,
                env=self.env,
            )
            if self.tried < self.kills:
                kind = self.rng.choice(KINDS)
                if self.wait_and_kill(process, sweep, kind):
                    self.tried += 1
                    self.by_kind[kind] += 1
                    problems = self.check_after_kill(sweep)
                    self.failures += [f"after kill {self.tried} ({kind}): {p}" for p in problems]
                    kills_here.append(not problems)
                    if self.verbose:
                        print(f"kill {self.tried}/{self.kills} ({kind}): {problems or 'ok'}")
                    resume = True
                    continue
            _, stderr = process.communicate()
            if process.returncode != 0:
                line = (stderr.decode().strip().splitlines() or ["(no output)"])[-1]
                self.failures.append(
                    f"{sweep.name}: a resume failed (exit {process.returncode}): {line}"
                )
                if kills_here:
                    kills_here[-1] = False
                resume = True
                if len(self.failures) > 20:
                    return
                continue
            break
        problems = self.compare_with_reference(sweep)
        self.failures += [f"{sweep.name}: {p}" for p in problems]
        if not problems:
            self.survived += sum(kills_here)
        shutil.rmtree(sweep, ignore_errors=True)

    def run(self) -> bool:
        self.make_reference()
        number = 0
        while self.tried < self.kills and len(self.failures) <= 20:
            self.one_sweep(number)
            number += 1
        kinds = ", ".join(f"{kind} {count}" for kind, count in self.by_kind.items())
        print(f"kills survived: {self.survived} / {self.tried} tried ({kinds}); {number} sweeps")
        if self.landed:
            places = ", ".join(f"{place} {count}" for place, count in self.landed.most_common())
            print(f"targeted kills landed: {places}")
        for failure in self.failures:
            print(f"FAILED {failure}")
        return self.survived == self.tried == self.kills and not self.failures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=100, help="SIGKILLs to send")
    parser.add_argument("--seed", type=int, default=0, help="seeds the kill moments and kinds")
    parser.add_argument("--iterations", type=int, default=30, help="iterations per run")
    parser.add_argument("--max-delay", type=float, default=4.0, help="longest 'delay' kill (s)")
    parser.add_argument("--work", type=Path, default=None, help="default: a temporary dir")
    parser.add_argument("--verbose", action="store_true", help="one line per kill")
    args = parser.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="kill_soak."))
    soak = Soak(
        kills=args.kills,
        seed=args.seed,
        work=work,
        iterations=args.iterations,
        max_delay=args.max_delay,
        verbose=args.verbose,
    )
    try:
        ok = soak.run()
    finally:
        if args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
