"""Where a training iteration's time goes: ``startcurriculum bench --profile TASK``.

:func:`profile_training` trains a short run of a paper preset's configuration (by default the
task's SG run: fig6a's SG PMM on the point maze, fig8's SG PMN on the key insertion, ...) into a
scratch directory, with every part of the loop behind a timer, and returns the wall time per
training iteration of each part. The timers are exclusive: a part's time leaves out the parts
it calls, so the rows add up to the whole (the rest is the loop itself, ``other``).

Parts: the rollout's physics (the MuJoCo tasks' batched ``Rollout`` calls), the rest of a task
step (observations, success tests), the policy's inference in the rollout, the rollout's own
bookkeeping, drawing starts, TRPO's policy step (gradient, conjugate gradient with its
Fisher-vector products, line search), the critic's fit, the advantages, the PM model and the
curriculum's update, evaluation (its physics, policy and the rest), the map snapshots and the
checkpoint and metrics I/O. Evaluation, refits and checkpoints happen every l iterations;
their cost is spread over the iterations profiled, which should be a multiple of l.

Early iterations are not typical (an untrained policy, starts near the goal), so the first
``warmup`` iterations run untimed.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from startcurriculum.errors import UserError
from startcurriculum.experiments.config import TrainConfig

#: the configuration profiled for each task: (preset, method)
PROFILED = {
    "maze-discrete": ("fig2b", "sg-pmm"),  # SG over the PMM of training rollouts
    "maze-continuous": ("fig3", "sg-pmm"),
    "maze-point": ("fig6a", "sg-pmm"),
    "maze-ant": ("fig6b", "sg-pmm"),
    "key-insertion": ("fig8", "sg-pmn"),
}

#: the rows of the table, in loop order
PARTS = (
    "rollout: physics",
    "rollout: task step (observations, success)",
    "rollout: policy inference",
    "rollout: bookkeeping",
    "rollout: drawing starts",
    "TRPO: advantages and batch",
    "TRPO: policy gradient",
    "TRPO: conjugate gradient (Fisher products)",
    "TRPO: line search",
    "TRPO: critic fit",
    "PM model and curriculum update",
    "evaluation: physics",
    "evaluation: task step (observations, success)",
    "evaluation: policy inference",
    "evaluation: bookkeeping",
    "map snapshots",
    "checkpoint and metrics I/O",
    "other",
)

#: TRPO.update's own timings (its statistics) → rows
_TRPO_TIMES = {
    "policy_gradient_time": "TRPO: policy gradient",
    "conjugate_gradient_time": "TRPO: conjugate gradient (Fisher products)",
    "line_search_time": "TRPO: line search",
    "critic_time": "TRPO: critic fit",
}


@dataclass
class IterationProfile:
    """Seconds per training iteration of each part (:data:`PARTS`)."""

    task: str
    preset: str
    method: str
    iterations: int
    warmup: int
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def total(self) -> float:
        return sum(self.seconds.values())

    def table(self) -> str:
        """A Markdown table: part, seconds per iteration, share of the whole."""
        lines = [
            f"{self.task} ({self.preset} {self.method}), iterations {self.warmup + 1}–"
            f"{self.warmup + self.iterations}: {self.total:.3f} s per iteration",
            "",
            "| part | s / iteration | share |",
            "|---|---:|---:|",
        ]
        total = self.total or 1.0
        for part in PARTS:
            value = self.seconds.get(part, 0.0)
            lines.append(f"| {part} | {value:.4f} | {100 * value / total:.1f} % |")
        lines.append(f"| **total** | **{self.total:.3f}** | 100 % |")
        return "\n".join(lines)


class _Clock:
    """Exclusive timers: each timed call's time minus that of the timed calls inside it."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.section = "rollout"
        self._inner: list[float] = []
        self.enabled = False

    def timed(self, fn: Callable[..., Any], label: Callable[[], str] | str) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if not self.enabled:
                return fn(*args, **kwargs)
            name = label if isinstance(label, str) else label()
            start = time.perf_counter()
            self._inner.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - start
                self.add(name, elapsed - self._inner.pop())
                if self._inner:
                    self._inner[-1] += elapsed

        return wrapper

    def add(self, name: str, seconds: float) -> None:
        self.totals[name] += seconds

    def take_from_enclosing(self, seconds: float) -> None:
        """Seconds already booked to a part of their own inside the running timed call."""
        if self._inner:
            self._inner[-1] += seconds

    @contextlib.contextmanager
    def in_section(self, section: str) -> Iterator[None]:
        previous, self.section = self.section, section
        try:
            yield
        finally:
            self.section = previous


def profile_config(task: str) -> tuple[str, str, TrainConfig]:
    """The preset run profiled for ``task`` (:data:`PROFILED`): preset, method and config."""
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import plan

    if task not in PROFILED:
        raise UserError(f"no profile for task {task!r}; valid are: {', '.join(PROFILED)}")
    preset_name, method = PROFILED[task]
    preset = get_preset(preset_name)
    jobs = [job for job in plan(preset, 1, 1, Path(".")) if job.method == method]
    return preset_name, method, jobs[0].config


def with_options(config: TrainConfig, options: str) -> TrainConfig:
    """``config`` with the JSON object ``options`` merged in: a block such as ``trpo`` or
    ``task_options`` key by key, any other key replaced. Bad JSON or a bad setting is one
    :class:`UserError`."""
    import json

    try:
        changes = json.loads(options)
    except json.JSONDecodeError as error:
        where = f"{error.msg} at {error.pos}"
        raise UserError(f"--options is not JSON ({where}): {options!r}") from None
    if not isinstance(changes, dict):
        raise UserError(f"--options must be a JSON object, got {options!r}")
    from startcurriculum.experiments.config import TASK_DEFAULTED

    data = config.to_dict()
    unknown = [key for key in changes if key not in data]
    if unknown:
        raise UserError(f"--options: no setting {unknown[0]!r}; valid are: {', '.join(data)}")
    # another component or task: the profiled one's settings of it do not apply, nor (for
    # a task) the settings the profiled task chose for its runs
    for changed, dropped in (
        ("curriculum", ("selector_options", "baseline_options")),
        ("performance", ("performance_options",)),
        ("task", ("task_options", *TASK_DEFAULTED, "trpo")),
    ):
        if changed in changes and changes[changed] != getattr(config, changed):
            for name in dropped:
                data.pop(name, None)
    for key, value in changes.items():
        block = data.get(key)
        if isinstance(value, dict) and isinstance(block, dict):
            data[key] = {**block, **value}
        else:
            data[key] = value
    return TrainConfig.from_dict(data).validate()


def profile_training(
    config: TrainConfig,
    iterations: int,
    warmup: int = 0,
    preset: str = "",
    method: str = "",
) -> IterationProfile:
    """Train ``warmup + iterations`` iterations of ``config`` in a scratch directory and time
    the last ``iterations`` part by part (see the module docstring)."""
    import startcurriculum.rl as rl
    from startcurriculum.experiments.rundir import RunDirectory
    from startcurriculum.experiments.train import Trainer

    if iterations < 1 or warmup < 0:
        raise UserError(
            f"profile needs iterations >= 1 and warmup >= 0, got {iterations}, {warmup}"
        )
    config = TrainConfig.from_dict({**config.to_dict(), "iterations": warmup + iterations})
    clock = _Clock()
    with tempfile.TemporaryDirectory(prefix="startcurriculum-profile-") as scratch:
        run = RunDirectory(Path(scratch) / "run")
        run.path.mkdir(parents=True)
        config.save(run.config_path)
        trainer = Trainer(config, run)
        _instrument(trainer, clock)
        original_collect = rl.collect
        rl.collect = clock.timed(original_collect, "rollout: bookkeeping")
        try:
            if warmup:
                trainer.config.iterations = warmup
                trainer.train()
                trainer.config.iterations = warmup + iterations
            clock.enabled = True
            start = time.perf_counter()
            trainer.train()
            clock.add("wall", time.perf_counter() - start)
        finally:
            rl.collect = original_collect
            for env in (trainer.env, trainer.eval_env):
                close = getattr(env, "close", None)
                if callable(close):
                    close()
        seconds = dict(clock.totals)
        measured = trainer.iteration - warmup
    wall = seconds.pop("wall", 0.0)
    seconds["other"] = max(wall - sum(seconds.values()), 0.0)
    per_iteration = {part: seconds.get(part, 0.0) / measured for part in PARTS}
    return IterationProfile(config.task, preset, method, measured, warmup, per_iteration)


def _instrument(trainer: Any, clock: _Clock) -> None:
    """Put every part of ``trainer``'s loop behind ``clock``."""
    for env, section in ((trainer.env, "rollout"), (trainer.eval_env, "evaluation")):
        for name in ("step", "step_rows"):  # every row, or the running ones (RowStepping)
            if hasattr(env, name):
                timed = clock.timed(
                    getattr(env, name), f"{section}: task step (observations, success)"
                )
                setattr(env, name, timed)
        sim = getattr(env, "_sim", None)
        for name in ("advance", "advance_rows"):
            if sim is not None and hasattr(sim, name):
                setattr(sim, name, clock.timed(getattr(sim, name), f"{section}: physics"))
    trainer.policy.act = clock.timed(
        trainer.policy.act, lambda: f"{clock.section}: policy inference"
    )
    trainer._sample_starts = clock.timed(trainer._sample_starts, "rollout: drawing starts")
    trainer.curriculum.observe = clock.timed(
        trainer.curriculum.observe, "PM model and curriculum update"
    )
    if trainer.side_map is not None:
        trainer.side_map.refit = clock.timed(
            trainer.side_map.refit, "PM model and curriculum update"
        )
    evaluate = clock.timed(trainer.evaluate, "evaluation: bookkeeping")

    def evaluate_in_section() -> Any:
        with clock.in_section("evaluation"):
            return evaluate()

    trainer.evaluate = evaluate_in_section
    trainer.save_map = clock.timed(trainer.save_map, "map snapshots")
    for name in ("save_checkpoint", "append_metrics"):
        setattr(
            trainer.run, name, clock.timed(getattr(trainer.run, name), "checkpoint and metrics I/O")
        )

    update = trainer.trpo.update

    def timed_update(rollout: Any) -> dict[str, float]:
        start = time.perf_counter()
        stats = update(rollout)
        elapsed = time.perf_counter() - start
        if clock.enabled:
            inner = 0.0
            for key, part in _TRPO_TIMES.items():
                clock.add(part, stats[key])
                inner += stats[key]
            clock.add("TRPO: advantages and batch", elapsed - inner)
            clock.take_from_enclosing(elapsed)
        return stats

    trainer.trpo.update = timed_update
