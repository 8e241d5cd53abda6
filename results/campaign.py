"""The MuJoCo campaign: paper-length runs carried across machines that do not stay up.

The plan (``results/campaign/plan.json``) lists sweeps: a preset, the methods, seeds and
iterations, the output directory and the commit every run of the sweep trains from. Three
commands, run from the repository root:

- ``python results/campaign.py run [--workers 2]`` trains the plan's sweeps in order, each from
  a detached worktree of its pinned commit (``../campaign-wt/<commit>``, made when missing), so
  that later changes of ``main`` never reach a run. Every run resumes from its checkpoint:
  rerun after any interruption, or on a fresh clone where ``carry`` committed the checkpoints.
- ``python results/campaign.py carry [--commit]`` stages what a fresh machine needs to go on:
  every run's config, metrics and provenance, and for each *unfinished* run its latest
  checkpoint (``checkpoint.pt``, about 230 kB for the point maze; never ``checkpoint.prev.pt``);
  a finished run's checkpoint leaves the index (where its sweep names an evaluation, once that
  exists; the evaluation's ``.npz`` and ``.png`` are committed with the run). It writes the
  ledger first; ``--commit`` commits the lot.
- A sweep of the plan may name ``"evaluate": {"rollouts": R, "out": DIR}``: as each of its runs
  finishes, ``run`` rolls the final policy out R times from every evaluation start
  (``startcurriculum evaluate``, with ``main``'s code, like ``report``) into
  ``DIR/<method>_seed_<seed>``. That needs the run's checkpoint, which ``carry`` drops once a
  run is finished, so ``carry`` keeps a finished run's checkpoint until its evaluation exists,
  and ``run`` first evaluates the finished runs that lack one.
- ``python results/campaign.py status`` writes and prints the ledger
  (``results/campaign/ledger.md``): per run the target and done iterations, the commits that
  trained it (``code.json``) and its state.

Runs copied into a sweep from earlier sweeps keep their own ``code.json``: the ledger shows
their commits, which may differ from the pin.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "results" / "campaign"
#: another plan (a trial of the scheduler on a tiny preset) by this variable; its ledger is
#: written beside it
PLAN = Path(os.environ.get("STARTCURRICULUM_CAMPAIGN_PLAN", CAMPAIGN / "plan.json"))
LEDGER = PLAN.parent / "ledger.md"


def load_plan() -> list[dict]:
    return json.loads(PLAN.read_text())["sweeps"]


def run_path(sweep: dict, method: str, seed: int) -> Path:
    return ROOT / sweep["out"] / method / f"seed_{seed}"


def run_dirs(sweep: dict) -> list[tuple[str, int, Path]]:
    return [
        (method, seed, run_path(sweep, method, seed))
        for method in sweep["methods"]
        for seed in range(sweep["seeds"])
    ]


def iterations_done(run: Path) -> int:
    path = run / "metrics.csv"
    if not path.is_file():
        return 0
    done = 0
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            try:
                done = max(done, int(row["iteration"]))
            except (KeyError, TypeError, ValueError):  # a half-written last row
                break
    return done


def commits(run: Path) -> list[str]:
    path = run / "code.json"
    if not path.is_file():
        return []
    records = json.loads(path.read_text())
    out: list[str] = []
    for record in records:
        mark = record["commit"][:7] + (" (dirty)" if record.get("dirty") else "")
        if mark not in out:
            out.append(mark)
    return out


def state(run: Path, target: int) -> str:
    if (run / "done.json").is_file() and iterations_done(run) >= target:
        return "finished"
    if (run / "checkpoint.pt").is_file():
        return "unfinished"
    return "not started" if not run.exists() else "no checkpoint"


def evaluation_dir(sweep: dict, method: str, seed: int) -> Path | None:
    """Where the sweep's evaluations of a run go (``None``: the sweep names none)."""
    spec = sweep.get("evaluate")
    return None if spec is None else ROOT / spec["out"] / f"{method}_seed_{seed}"


def evaluation_of(sweep: dict, method: str, seed: int) -> Path | None:
    """The run's evaluation as the sweep names it (``.npz`` and ``.png`` both written, of a
    policy at the sweep's target iteration or later), or ``None`` where there is none yet."""
    folder = evaluation_dir(sweep, method, seed)
    if folder is None:
        return None
    rollouts = sweep["evaluate"]["rollouts"]
    for path in sorted(folder.glob(f"iter_*_seed_0_rollouts_{rollouts}.npz")):
        iteration = path.name.split("_")[1]
        if (
            iteration.isdigit()
            and int(iteration) >= sweep["iterations"]
            and path.with_suffix(".png").is_file()
        ):
            return path
    return None


def needs_evaluation(sweep: dict, method: str, seed: int, run: Path) -> bool:
    return (
        evaluation_dir(sweep, method, seed) is not None
        and state(run, sweep["iterations"]) == "finished"
        and evaluation_of(sweep, method, seed) is None
    )


def evaluate(sweep: dict, method: str, seed: int, run: Path) -> bool:
    """Evaluate a finished run from every evaluation start, with ``main``'s ``evaluate``. A
    failure is reported and returned, not raised: the run stays finished, and ``carry`` keeps
    its checkpoint for a later try."""
    folder = evaluation_dir(sweep, method, seed)
    assert folder is not None
    if not (run / "checkpoint.pt").is_file():
        print(f"campaign: cannot evaluate {run}: its checkpoint.pt is gone", flush=True)
        return False
    command = [
        str(ROOT / ".venv" / "bin" / "python"),
        "-m",
        "startcurriculum.cli",
        "evaluate",
        str(run),
        "--rollouts",
        str(sweep["evaluate"]["rollouts"]),
        "--out",
        str(folder),
    ]
    print(f"campaign: evaluating {sweep['name']} {method}/seed_{seed}", flush=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run(command, env=env, cwd=ROOT)
    if evaluation_of(sweep, method, seed) is None:
        # a failure, or a policy older than the target (checkpoint.pt damaged, so the
        # evaluation fell back on checkpoint.prev.pt)
        print(
            f"campaign: evaluating {run} gave no evaluation at iteration "
            f"{sweep['iterations']} or later (exit {done.returncode})",
            flush=True,
        )
        return False
    return True


def ledger() -> str:
    lines = [
        "# The MuJoCo campaign's ledger",
        "",
        "Written by `python results/campaign.py status` (and `carry`) from the run "
        f"directories; the plan is `{_shown(PLAN)}`.",
        "",
        "| sweep | run | target | done | trained by | pinned | state |",
        "|---|---|---:|---:|---|---|---|",
    ]
    for sweep in load_plan():
        for method, seed, run in run_dirs(sweep):
            target = sweep["iterations"]
            shown = state(run, target)
            if needs_evaluation(sweep, method, seed, run):
                shown += ", not evaluated"
            elif evaluation_dir(sweep, method, seed) is not None and shown == "finished":
                shown += ", evaluated"
            lines.append(
                f"| {sweep['name']} | {method}/seed_{seed} | {target} | {iterations_done(run)} "
                f"| {', '.join(commits(run)) or '–'} | {sweep['commit'][:7]} "
                f"| {shown} |"
            )
    return "\n".join(lines) + "\n"


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def write_ledger() -> str:
    text = ledger()
    LEDGER.parent.mkdir(parents=True, exist_ok=True)
    LEDGER.write_text(text)
    return text


def worktree(commit: str) -> Path:
    path = ROOT.parent / "campaign-wt" / commit[:12]
    if not (path / "src" / "startcurriculum").is_dir():
        path.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), commit], check=True
        )
    return path


def pending(sweeps: list[dict]) -> list[tuple[dict, str, int]]:
    """Every run of the plan not yet finished, in the plan's order."""
    return [
        (sweep, method, seed)
        for sweep in sweeps
        for method, seed, path in run_dirs(sweep)
        if state(path, sweep["iterations"]) != "finished"
    ]


def pinned(sweep: dict) -> tuple[str, dict[str, str], Path]:
    """The interpreter, environment and working directory that run the sweep's pinned tree
    (its ``src`` first on the path, so its code, not ``main``'s, runs)."""
    tree = worktree(sweep["commit"])
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}
    return str(ROOT / ".venv" / "bin" / "python"), env, tree


def launch(sweep: dict, method: str, seed: int) -> subprocess.Popen:
    """One run, trained by ``train-one`` in a process of its own under the sweep's pinned
    tree."""
    python, env, tree = pinned(sweep)
    command = [python, str(Path(__file__).resolve()), "train-one", sweep["name"], method, str(seed)]
    print(f"campaign: {sweep['name']} {method}/seed_{seed} from {sweep['commit'][:12]}", flush=True)
    return subprocess.Popen(command, env=env, cwd=tree)


def finish(sweep: dict, workers: int) -> None:
    """The sweep's manifest and report, by the pinned tree's ``reproduce --resume`` once all
    its runs are finished (it trains nothing then)."""
    python, env, tree = pinned(sweep)
    command = [
        python,
        "-m",
        "startcurriculum.cli",
        "reproduce",
        sweep["preset"],
        "--seeds",
        str(sweep["seeds"]),
        "--iterations",
        str(sweep["iterations"]),
        "--workers",
        str(workers),
        "--out",
        str(ROOT / sweep["out"]),
        "--resume",
        "--no-progress",
    ]
    for method in sweep["methods"]:
        command += ["--only", method]
    print(f"campaign: {sweep['name']} finished, its report from {sweep['commit'][:12]}", flush=True)
    subprocess.run(command, check=True, env=env, cwd=tree)


def run(workers: int) -> None:
    """Keep ``workers`` runs training, in the plan's order, across sweeps: a new run starts
    as soon as any ends, so a sweep's last run never leaves a core idle until it ends. A
    sweep gets its report when its last run finishes. A failed run stops the campaign (the
    others already training are let finish); its traceback is in the campaign's output."""
    if workers <= 0:
        raise SystemExit("campaign: --workers must be a positive integer")
    sweeps = load_plan()
    todo = pending(sweeps)
    running: dict[tuple[str, str, int], subprocess.Popen] = {}
    failed: list[str] = []
    unevaluated: list[str] = []

    def evaluate_if_needed(sweep: dict, method: str, seed: int) -> None:
        path = run_path(sweep, method, seed)
        if needs_evaluation(sweep, method, seed, path):
            if not evaluate(sweep, method, seed, path):
                unevaluated.append(f"{sweep['name']} {method}/seed_{seed}")
            write_ledger()

    for sweep in sweeps:  # runs that finished before their sweep had an evaluation
        for method, seed, _ in run_dirs(sweep):
            evaluate_if_needed(sweep, method, seed)

    def busy() -> set[str]:  # the sweeps with a run training or still to train
        return {name for name, _, _ in running} | {sweep["name"] for sweep, _, _ in todo}

    # a sweep whose last run ended in an earlier invocation killed before its report
    ended = [
        sweep
        for sweep in sweeps
        if sweep["name"] not in busy() and not (ROOT / sweep["out"] / "sweep.json").is_file()
    ]
    while todo or running or ended:
        while todo and len(running) < workers and not failed:
            sweep, method, seed = todo.pop(0)
            running[(sweep["name"], method, seed)] = launch(sweep, method, seed)
        for sweep in ended:  # after the free slots are filled again
            finish(sweep, workers)
        ended = []
        if not running:
            break
        time.sleep(5)
        for key, process in list(running.items()):
            if process.poll() is None:
                continue
            del running[key]
            write_ledger()
            if process.returncode != 0:
                failed.append(f"{key[0]} {key[1]}/seed_{key[2]} (exit {process.returncode})")
                continue
            sweep = next(sweep for sweep in sweeps if sweep["name"] == key[0])
            evaluate_if_needed(sweep, key[1], key[2])  # on the core the run has freed
            if key[0] not in busy():
                ended += [sweep for sweep in sweeps if sweep["name"] == key[0]]
    write_ledger()
    if unevaluated:
        print(
            f"campaign: finished but not evaluated (carry keeps those checkpoints that are here): "
            f"{', '.join(unevaluated)}",
            flush=True,
        )
    if failed:
        raise SystemExit(f"campaign: failed runs: {', '.join(failed)}")


def train_one(name: str, method: str, seed: int) -> None:
    """Train one run of the sweep ``name`` with the code on the path (the pinned tree's, as
    ``launch`` sets it): its config is the one the tree's ``reproduce`` would give it."""
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import LOG, _log, plan
    from startcurriculum.experiments.train import train

    sweep = next(sweep for sweep in load_plan() if sweep["name"] == name)
    out = ROOT / sweep["out"]
    jobs = plan(get_preset(sweep["preset"]), sweep["seeds"], sweep["iterations"], out)
    job = next(job for job in jobs if job.method == method and job.seed == seed)
    log = out / LOG
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        train(job.config, job.path, resume=True)
    except BaseException as exc:
        failure = f"campaign: FAILED {job.path} ({type(exc).__name__}: {exc})"
        _log(log, failure, traceback.format_exc())
        raise
    _log(log, f"campaign: finished {job.path} in {time.perf_counter() - start:.1f} s")


def carry(commit: bool) -> None:
    write_ledger()
    # the sweeps' time estimates follow the finished runs (results/timings.py)
    subprocess.run(
        [sys.executable, str(ROOT / "results" / "timings.py")],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    timings = ROOT / "src" / "startcurriculum" / "experiments" / "timings.json"
    paths = [str(LEDGER), str(PLAN), str(timings)]
    for sweep in load_plan():
        out = ROOT / sweep["out"]
        for name in ("sweep.json", "sweep.log"):
            if (out / name).is_file():
                paths.append(str(out / name))
        for method, seed, run_dir in run_dirs(sweep):
            for name in ("config.json", "metrics.csv", "code.json", "done.json"):
                if (run_dir / name).is_file():
                    paths.append(str(run_dir / name))
            evaluation = evaluation_of(sweep, method, seed)
            if evaluation is not None:
                paths += [str(evaluation), str(evaluation.with_suffix(".png"))]
            checkpoint = run_dir / "checkpoint.pt"
            keep = state(run_dir, sweep["iterations"]) == "unfinished" or (
                needs_evaluation(sweep, method, seed, run_dir) and checkpoint.is_file()
            )
            if keep:
                subprocess.run(["git", "-C", str(ROOT), "add", "-f", str(checkpoint)], check=True)
            elif checkpoint.is_file():
                subprocess.run(
                    [
                        "git",
                        "-C",
                        str(ROOT),
                        "rm",
                        "-q",
                        "--cached",
                        "--ignore-unmatch",
                        str(checkpoint),
                    ],
                    check=True,
                )
    subprocess.run(["git", "-C", str(ROOT), "add", *paths], check=True)
    if commit:
        subprocess.run(
            [
                "git",
                "-C",
                str(ROOT),
                "commit",
                "-q",
                "-m",
                "campaign: carry the runs (ledger, metrics, latest checkpoints)",
            ],
            check=False,
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run_parser = sub.add_parser("run", help="train the plan's sweeps, resuming every run")
    run_parser.add_argument("--workers", type=int, default=2)
    carry_parser = sub.add_parser("carry", help="stage (and commit) what a fresh machine needs")
    carry_parser.add_argument("--commit", action="store_true")
    sub.add_parser("status", help="write and print the ledger")
    one_parser = sub.add_parser("train-one", help="train one run (run starts these)")
    one_parser.add_argument("sweep")
    one_parser.add_argument("method")
    one_parser.add_argument("seed", type=int)
    args = parser.parse_args(argv)
    if args.command == "run":
        run(args.workers)
    elif args.command == "train-one":
        train_one(args.sweep, args.method, args.seed)
    elif args.command == "carry":
        carry(args.commit)
    else:
        print(write_ledger(), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
