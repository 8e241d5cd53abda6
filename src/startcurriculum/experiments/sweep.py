"""Sweeps: a preset × seeds, run on an executor (a local process pool by default), resumable
after any interruption.

Each run lives in ``OUT/<method>/seed_<k>``. A run with ``done.json`` is finished and skipped;
any other run continues from its checkpoint (or starts over if it never wrote one), so a sweep
stopped at any point — a kill, a stopped session — continues with ``resume=True``.

The executor is anything with ``submit(fn, *args) -> future`` (``concurrent.futures`` pools, or
a cluster backend such as Ray behind the same interface), so that where runs execute is the
caller's choice. A run that fails does not stop the others: its traceback, captured as text
inside the worker so that it survives any process or machine boundary, goes to
``OUT/sweep.log``, and the sweep raises once every other run has ended.
"""

from __future__ import annotations

import dataclasses
import json
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Protocol

from startcurriculum.errors import UserError
from startcurriculum.experiments.config import TrainConfig, config_differences
from startcurriculum.experiments.presets import Preset
from startcurriculum.experiments.rundir import RunDirectory, atomic_write

#: the sweep's log, in its output directory: one entry per run started, finished or failed
LOG = "sweep.log"


class SweepExecutor(Protocol):
    """What a sweep needs of an executor: ``concurrent.futures.Executor.submit``."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any: ...


class SweepError(RuntimeError):
    """Runs of a sweep failed for a reason other than a user error (a bug, a crashed worker);
    the message names how many and where their tracebacks are."""


class RemoteTraceback(Exception):
    """A failed run's traceback, as text from the worker, chained under :class:`SweepError` so
    that Python shows where the first failure happened even when it was another process."""

    def __str__(self) -> str:
        return "\n" + str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class JobResult:
    """What a worker returns: plain data, so that it pickles across process boundaries."""

    path: str
    seconds: float
    #: None for a finished run; else the exception's type, message and formatted traceback
    error: str | None = None
    message: str = ""
    traceback: str = ""
    #: the failure was a :class:`UserError` (bad input, not a bug)
    user_error: bool = False


@dataclass(frozen=True)
class Job:
    method: str
    seed: int
    config: TrainConfig
    path: Path


def merge_settings(*layers: Mapping[str, object]) -> dict[str, object]:
    """Config dicts merged left to right; nested blocks (``task_options``, ``trpo``) key by
    key, so an override of one TRPO setting keeps the others."""
    out: dict[str, object] = {}
    for layer in layers:
        for key, value in layer.items():
            current = out.get(key)
            if isinstance(value, dict) and isinstance(current, dict):
                out[key] = merge_settings(current, value)
            else:
                out[key] = value
    return out


def plan(preset: Preset, seeds: int, iterations: int, out: Path, **overrides: object) -> list[Job]:
    """The preset's runs; ``overrides`` are config fields (``task_options={"layout": ...}``,
    ``trpo={"batch_size": ...}``) laid over every run."""
    jobs = []
    for method, settings in preset.methods.items():
        for seed in range(seeds):
            fields = merge_settings(
                preset.common, settings, overrides, {"seed": seed, "iterations": iterations}
            )
            config = TrainConfig.from_dict(fields).validate()
            jobs.append(Job(method, seed, config, out / method / f"seed_{seed}"))
    return jobs


def _run_job(job: Job) -> JobResult:
    """Train one job. Exceptions are caught here, in the worker, and returned with their
    formatted traceback: an exception object may not pickle, and a re-raised one across a
    process pool keeps only the parent's frames."""
    start = time.perf_counter()
    try:
        from startcurriculum.experiments.train import train

        train(job.config, job.path, resume=True)
    except Exception as exc:
        return JobResult(
            path=str(job.path),
            seconds=time.perf_counter() - start,
            error=type(exc).__name__,
            message=str(exc),
            traceback=traceback.format_exc(),
            user_error=isinstance(exc, UserError),
        )
    return JobResult(path=str(job.path), seconds=time.perf_counter() - start)


def run_sweep(
    preset: Preset,
    out: Path,
    seeds: int | None = None,
    iterations: int | None = None,
    workers: int = 2,
    resume: bool = False,
    progress: bool = False,
    executor: SweepExecutor | None = None,
    only: Sequence[str] | None = None,
    announce: Callable[[str], None] | None = None,
    **overrides: Any,
) -> list[Job]:
    """Run every job of the preset not yet finished; returns the jobs.

    Before the first run starts, the sweep's cost (:func:`sweep_cost`) goes to its log and to
    ``announce`` (the command line prints it).

    ``only`` names the preset's methods to train (default: all). The checks below still cover
    the whole grid, and the others' runs are left as they are: a grid can be trained a few
    methods at a time into one ``out``.

    ``executor`` None runs the jobs in a local process pool of ``workers`` processes (in this
    process when ``workers`` is 1); any other executor is used as given and left open, since
    its owner may run more on it. Failed runs are logged to ``OUT/sweep.log`` and the others
    go on; then a :class:`UserError` (every failure was one) or :class:`SweepError` is raised.
    """
    seeds = preset.default_seeds if seeds is None else seeds
    iterations = preset.default_iterations if iterations is None else iterations
    if seeds <= 0 or iterations <= 0 or workers <= 0:
        raise UserError("--seeds, --iterations and --workers must be positive integers")
    chosen = _chosen_methods(preset, only)
    jobs = plan(preset, seeds, iterations, out, **overrides)
    started = [job for job in jobs if RunDirectory(job.path).holds_run()]
    if started and not resume:
        raise UserError(
            f"{out} already holds runs of this sweep ({len(started)} of {len(jobs)}); "
            "pass --resume to continue them, or use a new --out"
        )
    for job in jobs:
        run = RunDirectory(job.path)
        if run.complete and run.config_path.exists():
            differences = config_differences(
                TrainConfig.load(run.config_path).to_dict(), job.config.to_dict()
            )
            if differences:
                raise UserError(
                    f"cannot resume {out}: finished run {job.path} differs in "
                    f"{', '.join(differences)}; resume with the same settings, or use a new --out"
                )
    # one sweep at a time in a directory: a second `reproduce` with the same --out is refused
    mine = [job for job in jobs if job.method in chosen]
    with RunDirectory(out).lock():
        _train_all(
            preset,
            out,
            mine,
            chosen,
            seeds,
            iterations,
            overrides,
            executor,
            workers,
            progress,
            announce,
        )
    return mine


def _chosen_methods(preset: Preset, only: Sequence[str] | None) -> set[str]:
    """The methods ``only`` names (all of the preset's when None); an unknown name is a
    :class:`UserError` listing the valid ones."""
    if only is None:
        return set(preset.methods)
    unknown = [name for name in only if name not in preset.methods]
    if unknown or not only:
        raise UserError(
            f"preset {preset.name} has no method {', '.join(unknown) or '(none given)'}; "
            f"valid are: {', '.join(preset.methods)}"
        )
    return set(only)


def _train_all(
    preset: Preset,
    out: Path,
    mine: list[Job],
    chosen: set[str],
    seeds: int,
    iterations: int,
    overrides: dict[str, Any],
    executor: SweepExecutor | None,
    workers: int,
    progress: bool,
    announce: Callable[[str], None] | None,
) -> None:
    """:func:`run_sweep` past its checks, with the directory held: trains the jobs ``mine``
    (those of the ``chosen`` methods) not yet finished."""
    RunDirectory(out).create()
    RunDirectory(out).remove_leftovers()
    _write_manifest(out, preset, seeds, iterations, overrides)
    todo = [job for job in mine if not RunDirectory(job.path).complete]
    log = out / LOG
    which = "" if chosen == set(preset.methods) else f" (methods {', '.join(sorted(chosen))})"
    _log(log, f"sweep {preset.name}{which}: {len(todo)} of {len(mine)} runs to train")
    cost = sweep_cost(todo, workers if executor is None else None)
    if cost:
        _log(log, cost)
        if announce is not None:
            announce(cost)
    failures: list[JobResult] = []
    bar = _bar(len(mine), len(mine) - len(todo), progress)
    try:
        for job, result in _execute(todo, executor, workers):
            if result.error is None:
                _log(log, f"finished {job.path} in {result.seconds:.1f} s")
            else:
                failures.append(result)
                _log(log, f"FAILED {job.path} ({result.error}: {result.message})", result.traceback)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if failures:
        first = failures[0]
        message = (
            f"{len(failures)} of {len(todo)} run(s) failed, first {first.path}: "
            f"{first.error}: {first.message}; tracebacks in {log}"
        )
        _log(log, message)
        if all(failure.user_error for failure in failures):
            raise UserError(message)
        raise SweepError(message) from RemoteTraceback(first.traceback)
    _log(log, f"sweep {preset.name}{which}: all {len(mine)} runs finished")


def _execute(
    jobs: list[Job], executor: SweepExecutor | None, workers: int
) -> Iterator[tuple[Job, JobResult]]:
    """Each job with its result, as the jobs end. A future that raises (the worker died, the
    executor refused the job) yields a failure with the traceback seen here."""
    if executor is None and workers == 1:
        for job in jobs:
            yield job, _run_job(job)
        return
    if executor is None:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield from _collect(pool, jobs)
    else:
        yield from _collect(executor, jobs)


def _collect(executor: SweepExecutor, jobs: list[Job]) -> Iterator[tuple[Job, JobResult]]:
    futures = [(executor.submit(_run_job, job), job) for job in jobs]
    by_future = {id(future): job for future, job in futures}
    ordered: Iterable[Any]
    if all(isinstance(future, Future) for future, _ in futures):
        ordered = as_completed([future for future, _ in futures])
    else:  # a future-like object without as_completed support: wait in submission order
        ordered = [future for future, _ in futures]
    for future in ordered:
        job = by_future[id(future)]
        try:
            result = future.result()
        except Exception as exc:
            result = JobResult(
                path=str(job.path),
                seconds=0.0,
                error=type(exc).__name__,
                message=str(exc),
                traceback="".join(traceback.format_exception(exc)),
                user_error=isinstance(exc, UserError),
            )
        yield job, result


def sweep_cost(jobs: Sequence[Job], workers: int | None = None) -> str | None:
    """The cost of training ``jobs`` from scratch, in core-hours (one run holds one core), in
    all and per task — a task and its layout, e.g. one generated maze — and, given the local
    ``workers``, the wall-clock time; from the measured seconds per iteration
    (:func:`~startcurriculum.experiments.presets.iteration_seconds`). None when there is
    nothing to train or a task has no measured figure. Runs resumed from a checkpoint cost
    less than this."""
    from startcurriculum.experiments.presets import format_duration, iteration_seconds

    per_task: dict[str, float] = {}
    for job in jobs:
        rate = iteration_seconds(job.config.task, job.config.performance, job.config.curriculum)
        if rate is None:
            return None
        layout = job.config.task_options.get("layout")
        name = job.config.task if layout is None else f"{job.config.task} {layout}"
        per_task[name] = per_task.get(name, 0.0) + job.config.iterations * rate / 3600
    if not per_task:
        return None
    total = sum(per_task.values())
    each = sorted(per_task.values())
    spread = f"{each[0]:.2f}" if each[0] == each[-1] else f"{each[0]:.2f}–{each[-1]:.2f}"
    line = f"cost: {total:.1f} core-hours for {len(jobs)} runs on {len(per_task)} task"
    if len(per_task) > 1:
        line += f"s ({spread} core-hours per task)"
    if workers is not None:
        wall = total * 3600 / max(1, min(workers, len(jobs)))
        line += f", about {format_duration(wall)} with {workers} worker{'s' * (workers > 1)}"
    return line


def _log(path: Path, line: str, detail: str = "") -> None:
    """Append a timestamped entry to the sweep log (``detail``, e.g. a traceback, below it)."""
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    text = f"[{stamp}] {line}\n"
    if detail:
        text += detail.rstrip("\n") + "\n"
    with path.open("a", encoding="utf-8") as handle:
        handle.write(text)


def _write_manifest(
    out: Path, preset: Preset, seeds: int, iterations: int, overrides: dict[str, Any]
) -> None:
    manifest = {
        "preset": preset.name,
        "description": preset.description,
        "seeds": seeds,
        "iterations": iterations,
        "paper_seeds": preset.paper_seeds,
        "paper_iterations": preset.paper_iterations,
        "methods": preset.methods,
        "overrides": {
            key: (
                dataclasses.asdict(value)
                if dataclasses.is_dataclass(value) and not isinstance(value, type)
                else value
            )
            for key, value in overrides.items()
        },
    }
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    atomic_write(out / "sweep.json", lambda handle: handle.write(text), binary=False)


def _bar(total: int, done: int, enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=done, unit="run", desc="sweep", dynamic_ncols=True)
