"""Sweeps: a preset × seeds, run in a local process pool, resumable after any interruption.

Each run lives in ``OUT/<method>/seed_<k>``. A run with ``done.json`` is finished and skipped;
any other run continues from its checkpoint (or starts over if it never wrote one), so a sweep
stopped at any point — a kill, a stopped session — continues with ``resume=True``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from startcurriculum.errors import UserError
from startcurriculum.experiments.config import TrainConfig, config_differences
from startcurriculum.experiments.presets import Preset
from startcurriculum.experiments.rundir import RunDirectory, atomic_write


@dataclass(frozen=True)
class Job:
    method: str
    seed: int
    config: TrainConfig
    path: Path


def plan(preset: Preset, seeds: int, iterations: int, out: Path, **overrides: Any) -> list[Job]:
    jobs = []
    for method, settings in preset.methods.items():
        for seed in range(seeds):
            fields = {**preset.common, **settings, **overrides, "seed": seed}
            config = TrainConfig(iterations=iterations, **fields).validate()
            jobs.append(Job(method, seed, config, out / method / f"seed_{seed}"))
    return jobs


def _run_job(job: Job) -> tuple[str, float]:
    from startcurriculum.experiments.train import train

    start = time.perf_counter()
    train(job.config, job.path, resume=True)
    return str(job.path), time.perf_counter() - start


def run_sweep(
    preset: Preset,
    out: Path,
    seeds: int | None = None,
    iterations: int | None = None,
    workers: int = 2,
    resume: bool = False,
    progress: bool = False,
    **overrides: Any,
) -> list[Job]:
    """Run every job of the preset not yet finished; returns the jobs."""
    seeds = preset.default_seeds if seeds is None else seeds
    iterations = preset.default_iterations if iterations is None else iterations
    if seeds <= 0 or iterations <= 0 or workers <= 0:
        raise UserError("--seeds, --iterations and --workers must be positive integers")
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
    RunDirectory(out).create()
    _write_manifest(out, preset, seeds, iterations, overrides)
    todo = [job for job in jobs if not RunDirectory(job.path).complete]
    failures: list[str] = []
    bar = _bar(len(jobs), len(jobs) - len(todo), progress)
    if workers == 1:
        for job in todo:
            _run_job(job)
            if bar is not None:
                bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(_run_job, job): job for job in todo}
            for future in as_completed(futures):
                try:
                    future.result()
                except Exception as exc:  # keep the other runs going; report at the end
                    failures.append(f"{futures[future].path}: {exc}")
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    if failures:
        raise UserError(f"{len(failures)} run(s) failed, first: {failures[0]}")
    return jobs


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
            key: dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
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
