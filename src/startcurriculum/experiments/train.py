"""The training loop: Algorithm 1 around TRPO, with evaluation, snapshots and exact resume.

One loop serves every curriculum and PM model; presets for the paper's figures are thin
configurations over it. Each iteration: draw starts from the curriculum, collect whole
episodes, take one TRPO step, hand the episodes to the curriculum. Every l iterations (when the
curriculum updates) the policy is evaluated under uniform starts, a metrics row is written and
the run is checkpointed atomically, so a kill at any moment loses at most the iterations since
the last checkpoint, and ``resume=True`` replays them bit for bit.
"""

from __future__ import annotations

import contextlib
import errno
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.baselines.base import DrawsStartMap, SelfPlaying, StartGenerator
from startcurriculum.envs.base import GroupsStarts, group_success, observation_dim
from startcurriculum.episodes import StartQueue, TrajectoryBatch, check_batch
from startcurriculum.errors import UserError, warn
from startcurriculum.experiments.components import make_env, make_generator
from startcurriculum.experiments.config import TrainConfig, config_differences
from startcurriculum.experiments.provenance import code_record
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.performance.base import MapPerformance, PerformanceModel, SpendsSteps
from startcurriculum.selection import grid_gradient_norm
from startcurriculum.spaces import StartSpace
from startcurriculum.streams import (
    EVALUATION,
    GENERATOR,
    SNAPSHOT,
    TASK,
    TRUTH_ROLLOUTS,
    seed_key,
    stream,
    training,
)


# The run's random streams: startcurriculum/streams.py (training draws from a checkpointed
# generator, evaluation and ground-truth maps from generators keyed by the iteration).
def _seed_task(task: Any, seed: list[int]) -> None:
    """Seed a task whose resets are random (the ant's joint noise: it has ``seed(seed)``) from
    the run's seed, one stream per task instance; tasks with deterministic resets have none."""
    reseed = getattr(task, "seed", None)
    if callable(reseed):
        reseed(seed)


def _task_generators(*tasks: Any) -> list[np.random.Generator | None]:
    """The random generators the tasks draw from as they run (the ant's reset noise, the
    discrete maze's slip: a ``rng`` attribute), None for a task without one; checkpointed, so
    a resumed run draws what an uninterrupted one would have."""
    return [
        rng if isinstance(rng := getattr(task, "rng", None), np.random.Generator) else None
        for task in tasks
    ]


@dataclass
class TrainResult:
    run_dir: Path
    iterations: int
    success_rate: float
    wall_time: float


def evaluation_starts(config: TrainConfig, space: StartSpace, iteration: int) -> np.ndarray:
    """The uniform-start evaluation set: the space's fixed set (every free cell of a grid)
    × eval_rollouts (default), or the paper's eval_starts random feasible starts drawn afresh
    at each evaluation."""
    if config.eval_protocol == "grid":
        return grid_evaluation_starts(config.seed, space, config.eval_rollouts)
    rng = stream(config.seed, EVALUATION, iteration, 1)
    return space.sample_uniform(config.eval_starts, rng)


def grid_evaluation_starts(seed: int, space: StartSpace, per_start: int) -> np.ndarray:
    """The grid protocol's fixed evaluation set of a run of ``seed``: the space's evaluation
    starts (every free cell, a finite set's subset), ``per_start`` times each."""
    return space.evaluation_starts(per_start, stream(seed, EVALUATION, 0))


class Trainer:
    """Builds a run from its config and trains it, writing into a :class:`RunDirectory`."""

    def __init__(self, config: TrainConfig, run: RunDirectory):
        import torch

        from startcurriculum.rl import TRPO, ValueFunction, make_policy

        self.config = config.validate()
        self.run = run
        torch.manual_seed(config.seed)
        # Small networks: one thread is as fast here and keeps results bit-identical.
        torch.set_num_threads(1)
        self.env = make_env(config)
        self.eval_env = make_env(config)
        _seed_task(self.env, seed_key(config.seed, TASK, 0))
        _seed_task(self.eval_env, seed_key(config.seed, TASK, 1))
        self.space = self.env.start_space
        hidden = config.trpo.hidden
        self.policy = make_policy(self.env, hidden=hidden, learn_std=config.trpo.learn_std)
        self.value_fn = ValueFunction(observation_dim(self.env), hidden=hidden)
        self.trpo = TRPO(self.policy, self.value_fn, config.trpo)
        self.curriculum: StartGenerator
        #: the PM model the maps draw J from (the curriculum's own, or a baseline's side map)
        self.performance: PerformanceModel | None
        #: a PM model the loop feeds itself: the one a baseline keeps beside it for the maps
        self.side_map: PerformanceModel | None
        self.curriculum, self.performance, self.side_map = make_generator(
            config,
            self.space,
            stream(config.seed, GENERATOR),
            value_fn=self.value_fn,
            env=self.eval_env,
            rollout=self._truth_rollout,
        )
        self.rng = training(config.seed)
        self.iteration = 0
        self.env_steps = 0
        self.eval_steps = 0
        self.rows = 0
        #: curriculum updates since training began (rows are written every eval_every)
        self.updates_seen = 0
        self.wall_time = 0.0
        self._window: list[dict[str, float]] = []
        #: a TensorBoard SummaryWriter receiving every metrics row (see :func:`train`)
        self.tensorboard: Any = None

    # -- pieces -----------------------------------------------------------------------------
    @property
    def baseline(self) -> bool:
        """The run's curriculum is a baseline (it proposes starts itself)."""
        return self.config.baseline

    @property
    def truth_steps(self) -> int:
        """Environment steps the PM model spent outside training (ground-truth maps)."""
        model = self.performance
        return model.extra_steps if isinstance(model, SpendsSteps) else 0

    def _truth_rollout(self, starts: np.ndarray) -> TrajectoryBatch:
        from startcurriculum.rl import run_episodes

        # Keyed by the update about to happen (0 = before training), unique for every l.
        update = self.curriculum.updates
        rng = stream(self.config.seed, TRUTH_ROLLOUTS, update)
        return run_episodes(self.eval_env, self.policy, starts, rng).to_batch()

    def evaluate(self) -> tuple[float, int, dict[str, float]]:
        """Goal-reaching probability under uniform starts, the steps it cost, and for a task
        that groups its starts (:class:`~startcurriculum.envs.base.GroupsStarts`) each
        group's, as ``success_rate_<name>`` (NaN for a group no evaluation start is in)."""
        from startcurriculum.rl import run_episodes

        starts = evaluation_starts(self.config, self.space, self.iteration)
        rng = stream(self.config.seed, EVALUATION, self.iteration)
        episodes = run_episodes(self.eval_env, self.policy, starts, rng)
        groups: dict[str, float] = {}
        if isinstance(self.eval_env, GroupsStarts):
            found = group_success(self.eval_env.start_groups(starts), episodes.success)
            groups = {f"success_rate_{name}": rate for name, (_, rate) in found.items()}
        return float(episodes.success.mean()), int(episodes.lengths.sum()), groups

    def _sample_starts(self, n: int) -> np.ndarray:
        return self.curriculum.sample(n, self.rng)

    # -- checkpoint -------------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "env_steps": self.env_steps,
            "eval_steps": self.eval_steps,
            "rows": self.rows,
            "updates_seen": self.updates_seen,
            "wall_time": self.wall_time,
            "rng": self.rng.bit_generator.state,
            "policy": self.policy.state_dict(),
            "value_fn": self.value_fn.state_dict(),
            "curriculum": self.curriculum.state_dict(),
            **({"side_map": self.side_map.state_dict()} if self.side_map is not None else {}),
            "window": list(self._window),
            "task_rngs": [
                None if rng is None else rng.bit_generator.state
                for rng in _task_generators(self.env, self.eval_env)
            ],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.env_steps = int(state["env_steps"])
        self.eval_steps = int(state["eval_steps"])
        self.rows = int(state["rows"])
        # checkpoints written before eval_every: a row at every update
        self.updates_seen = int(state.get("updates_seen", self.rows))
        self.wall_time = float(state["wall_time"])
        self.rng.bit_generator.state = state["rng"]
        self.policy.load_state_dict(state["policy"])
        self.value_fn.load_state_dict(state["value_fn"])
        self.curriculum.load_state_dict(state["curriculum"])
        if self.side_map is not None:
            self.side_map.load_state_dict(state["side_map"])
        self._window = list(state["window"])
        # checkpoints written before the tasks' generators were saved have none to restore
        saved = state.get("task_rngs", [None, None])
        for rng, rng_state in zip(_task_generators(self.env, self.eval_env), saved, strict=True):
            if rng is not None and rng_state is not None:
                rng.bit_generator.state = rng_state

    def save_map(self) -> None:
        """A map snapshot of the current iteration: J and the start distribution (the
        generator's own where it draws them, else estimated from draws of a side stream)."""
        rng = stream(self.config.seed, SNAPSHOT, self.iteration)
        curriculum = self.curriculum
        if isinstance(curriculum, DrawsStartMap):
            arrays = curriculum.start_map(rng)
        else:
            arrays = self._drawn_map(rng)
        grid = self.space.cells
        if grid is not None:
            values = arrays["performance"]
            arrays["score"] = grid_gradient_norm(values, grid.free, self._half_one_sided)
            arrays["free"] = grid.free
            arrays["goal"] = np.asarray(grid.goal)
            # where the cells lie in the task's units, for the maps' axes
            arrays["cell_origin"] = np.asarray(grid.origin, dtype=float)
            arrays["cell_size"] = grid.sizes.copy()
            holes = getattr(getattr(self.env, "layout", None), "holes", None)
            if isinstance(holes, np.ndarray) and holes.shape == grid.free.shape:
                arrays["holes"] = holes  # the discrete maze's, drawn apart from walls
        self.run.save_map(self.iteration, **arrays)

    def _drawn_map(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """A generator that does not draw its own map (a baseline): its start distribution
        estimated from draws of ``rng``, J from the side map (zero where there is none)."""
        grid = self.space.cells
        if grid is None:
            candidates = self.curriculum.sample(1024, rng)
            probabilities = np.full(candidates.shape[0], 1.0 / candidates.shape[0])
            values = (
                self.side_map.predict(candidates)
                if self.side_map is not None
                else np.zeros(candidates.shape[0])
            )
            return {"candidates": candidates, "performance": values, "probabilities": probabilities}
        cells = grid.cell_index(self.curriculum.sample(4096, rng))
        probabilities = grid.to_grid(np.bincount(cells, minlength=grid.n_cells) / 4096)
        side_map = self.side_map
        if side_map is None:
            values = np.zeros(grid.shape)
        elif isinstance(side_map, MapPerformance):
            values = side_map.values
        else:
            raise TypeError(f"a baseline's side map must be a map model, not {side_map!r}")
        return {"performance": values, "probabilities": probabilities}

    @property
    def _half_one_sided(self) -> bool:
        """SG's rule at walls for the maps' gradient score: the run's SG setting, else the
        default (the released code's ½)."""
        return bool(self.config.selector_options.get("half_one_sided", True))

    # -- the loop ---------------------------------------------------------------------------
    def train(self, progress: bool = False) -> TrainResult:
        from startcurriculum.rl import collect

        config = self.config
        start_wall = time.perf_counter() - self.wall_time
        self.curriculum.begin()
        if self.iteration == 0:
            self.save_map()
        bar = _progress(config.iterations, self.iteration, progress)
        success_rate = float("nan")
        # A self-playing generator (asymmetric self-play) may hand over the learner's batch
        # for an iteration: self-play episodes with their own rewards.
        self_play = self.curriculum.self_play if isinstance(self.curriculum, SelfPlaying) else None
        while self.iteration < config.iterations:
            t0 = time.perf_counter()
            rollout = None
            if self_play is not None:
                rollout = self_play(self.iteration, self.policy, self.rng)
            if rollout is None:
                n_slots = min(config.parallel_episodes, config.trpo.batch_size)
                rollout = collect(
                    self.env,
                    self.policy,
                    StartQueue(self._sample_starts, chunk=n_slots),
                    config.trpo.batch_size,
                    self.rng,
                    n_slots=n_slots,
                )
            t1 = time.perf_counter()
            stats = self.trpo.update(rollout)
            t2 = time.perf_counter()
            # the update's GAE goes with the episodes (PLR scores starts by it)
            batch = replace(rollout.to_batch(), advantages=self.trpo.last_advantages)
            batch = check_batch(batch, self.space)
            updated = self.curriculum.observe(batch)
            if self.side_map is not None:
                self.side_map.observe(batch)
                if (self.iteration + 1) % config.update_every == 0:
                    self.side_map.refit()
            t3 = time.perf_counter()
            self.iteration += 1
            self.env_steps += batch.num_steps
            self._window.append(
                {
                    "train_success": batch.success_rate,
                    "rollout_time": t1 - t0,
                    "update_time": t2 - t1,
                    "curriculum_time": t3 - t2,
                    "iteration_time": t3 - t0,
                    "kl": float(stats.get("kl", np.nan)),
                    "entropy": float(stats.get("entropy", np.nan)),
                    "value_loss": float(stats.get("value_loss", np.nan)),
                }
            )
            if bar is not None:
                bar.update(1)
            self.updates_seen += int(updated)
            due = updated and self.updates_seen % config.eval_every == 0
            if due or self.iteration == config.iterations:
                success_rate = self._checkpoint_point(start_wall)
                if bar is not None:
                    bar.set_postfix(success=f"{success_rate:.3f}")
        if bar is not None:
            bar.close()
        rows = self.run.read_metrics()
        if rows:
            success_rate = float(rows[-1]["success_rate"])
        self.run.mark_done(
            {
                "iterations": self.iteration,
                "success_rate": success_rate,
                "wall_time": self.wall_time,
            }
        )
        return TrainResult(self.run.path, self.iteration, success_rate, self.wall_time)

    def _checkpoint_point(self, start_wall: float) -> float:
        """Evaluate, write a metrics row (and a map snapshot), checkpoint atomically."""
        t0 = time.perf_counter()
        success_rate, steps, groups = self.evaluate()
        eval_time = time.perf_counter() - t0
        self.eval_steps += steps
        window = self._window
        mean = {key: float(np.mean([w[key] for w in window])) for key in window[0]}
        self.wall_time = time.perf_counter() - start_wall
        row: dict[str, Any] = {
            "iteration": self.iteration,
            "env_steps": self.env_steps,
            "extra_steps": self.eval_steps + self.truth_steps + self.curriculum.extra_steps,
            "truth_steps": self.truth_steps,
            "eval_steps": self.eval_steps,
            **({"curriculum_steps": self.curriculum.extra_steps} if self.baseline else {}),
            "success_rate": success_rate,
            **groups,
            "train_success": mean["train_success"],
            **self.curriculum.stats(),
            "kl": mean["kl"],
            "entropy": mean["entropy"],
            "value_loss": mean["value_loss"],
            "iteration_time": mean["iteration_time"],
            "rollout_time": mean["rollout_time"],
            "update_time": mean["update_time"],
            "curriculum_time": mean["curriculum_time"],
            "eval_time": eval_time,
            "wall_time": self.wall_time,
        }
        self.run.append_metrics(row)
        if self.tensorboard is not None:
            for key, value in row.items():
                group = "timing" if key.endswith("_time") else "train"
                self.tensorboard.add_scalar(f"{group}/{key}", float(value), self.iteration)
            self.tensorboard.flush()
        self.rows += 1
        self._window = []
        if self.iteration % self.config.map_every == 0 or self.iteration == self.config.iterations:
            self.save_map()
        self.run.save_checkpoint(self.state_dict())
        return success_rate


def _progress(total: int, done: int, enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # progress bars are a nicety, never a requirement
        return None
    return tqdm(total=total, initial=done, unit="it", desc="train", dynamic_ncols=True)


def train(
    config: TrainConfig,
    out: Path | str,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = False,
    tensorboard: Path | str | None = None,
) -> TrainResult:
    """Train one run into ``out``; ``resume`` continues a run found there from its checkpoint.

    ``tensorboard`` names a directory that receives every metrics row as TensorBoard scalars
    (``train/success_rate``, ``train/start_entropy``, ``train/pm_coverage``, ...; needs the
    ``tensorboard`` package). It is a view of ``metrics.csv``, not part of the run: after a
    kill and ``--resume`` the replayed rows are written to it again.

    Without ``resume`` or ``overwrite``, an existing run in ``out`` is an error, so that nothing
    already written is lost by a mistyped command. Resuming needs the run's own settings, except
    that a larger ``iterations`` extends it (not SPCRL, whose temperature schedule is tied to
    the planned length). Everything is built before the directory is touched, so a bad setting
    (a missing layout, a map model on a space without cells) writes nothing.
    """
    config.validate()
    run = RunDirectory(out)
    if run.holds_run() and not (resume or overwrite):
        raise UserError(
            f"{run.path} already holds a run; pass --resume to continue it "
            "or --overwrite to replace it"
        )
    extend = False
    if resume and run.config_path.exists():
        saved = TrainConfig.load(run.config_path)
        extend = _check_resumable(run, saved, config)
    trainer = Trainer(config, run)
    # Read before anything is written: a run with no intact checkpoint is refused untouched.
    checkpoint = run.load_checkpoint(max_rows=len(run.read_metrics())) if resume else None
    writer = _tensorboard_writer(tensorboard) if tensorboard is not None else None
    with _disk_errors(run), run.lock():
        if overwrite and not resume:
            run.clear()
        if checkpoint is not None:
            trainer.load_state_dict(checkpoint.state)
            run.adopt_checkpoint(checkpoint)
            run.remove_leftovers()
            run.truncate_metrics(trainer.rows)
            damaged = run.check_maps(trainer.iteration)
            if trainer.iteration in damaged:  # the state it was drawn from is the one just loaded
                trainer.save_map()
                damaged.remove(trainer.iteration)
            if damaged:
                names = ", ".join(run.map_path(at).name for at in damaged)
                warn(
                    f"{run.path}: damaged map snapshot(s) {names} cannot be redrawn; left as found"
                )
            if extend:
                config.save(run.config_path)
            if trainer.iteration < config.iterations:  # done.json, if any, is past the checkpoint
                run.done_path.unlink(missing_ok=True)
        else:
            # A run killed before its first checkpoint starts over.
            run.clear()
            config.save(run.config_path)
        if trainer.iteration < config.iterations:  # a finished run resumed trains nothing
            run.record_code(code_record(trainer.iteration))
        trainer.tensorboard = writer
        try:
            return trainer.train(progress=progress)
        finally:
            if writer is not None:
                writer.close()


#: write failures that are the machine's state, not a bug: said in one line
_DISK_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO}


@contextlib.contextmanager
def _disk_errors(run: RunDirectory) -> Iterator[None]:
    """A full disk, a read-only or vanished file system as a one-line :class:`UserError`.
    Every file is written atomically or appended row by row, so what was there stays intact
    (a half-written metrics row is dropped by the next resume)."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in _DISK_ERRORS:
            raise
        where = exc.filename or run.path
        raise UserError(
            f"cannot write {where}: {exc.strerror}; the run's files are intact up to its last "
            "checkpoint: make room (or make it writable) and continue with --resume"
        ) from None


def _tensorboard_writer(directory: Path | str) -> Any:
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise UserError(
            "--tensorboard needs the tensorboard package: pip install tensorboard"
        ) from None
    return SummaryWriter(log_dir=str(directory))


def _check_resumable(run: RunDirectory, saved: TrainConfig, config: TrainConfig) -> bool:
    """Whether resuming ``run`` (saved config) with ``config`` extends it; else a one-line
    error unless the two agree."""
    differences = config_differences(saved.to_dict(), config.to_dict())
    if not differences:
        return False
    only_length = all(d.startswith("iterations ") for d in differences)
    if only_length and config.iterations > saved.iterations:
        if not config.baseline and "planned-length" in config.component("selector").tags:
            raise UserError(
                f"cannot extend {run.path}: {config.curriculum}'s schedule is tied to the "
                f"planned {saved.iterations} iterations; train a new run of {config.iterations}"
            )
        return True
    raise UserError(
        f"cannot resume {run.path}: its config differs in {', '.join(differences)}; "
        "resume with the same settings (a larger --iterations extends it), or use a new --out"
    )
