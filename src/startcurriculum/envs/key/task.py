"""The key insertion as a registered task: its settings (a run's ``task_options``), the
factory over the cached feasible starts, and its Gymnasium face.

The model and the task's dynamics are :mod:`.key_insertion`; the starts, made by random walks
out of the lock, :mod:`.key_starts`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from startcurriculum.envs.base import TaskEnv
from startcurriculum.envs.key.key_insertion import KeyInsertion
from startcurriculum.envs.key.key_starts import (
    PAPER_STARTS,
    ProbeTableCache,
    initial_indices,
    load_starts,
)
from startcurriculum.envs.mujoco.mujoco_maze import check_threads, positive
from startcurriculum.envs.registry import register_task
from startcurriculum.errors import UserError
from startcurriculum.selection.spatial_gradient import SpatialGradient


def make_key_insertion(
    starts: int | None = None,
    starts_seed: int = 0,
    cache: str | Path | None = None,
    horizon: int = 500,
    threads: int = 1,
    evaluation_size: int = 100,
) -> KeyInsertion:
    """The task over the cached feasible starts (``starts`` of them, default the paper's
    230 000, from ``starts_seed``; generated into ``cache`` on first use, as are the tables
    of SG's probes around them)."""
    count = PAPER_STARTS if starts is None else positive("starts", starts, int)
    directory = None if cache is None else Path(cache)
    states, _ = load_starts(count, starts_seed, directory)
    return KeyInsertion(
        states,
        initial_indices(states),
        horizon=horizon,
        threads=threads,
        evaluation_size=evaluation_size,
        probe_store=ProbeTableCache(count, starts_seed, directory),
    )


class KeyInsertionEnv(TaskEnv):
    """The key insertion as a Gymnasium environment (``startcurriculum/KeyInsertion-v0``).

    ``reset(options={"start": q})`` starts at the joint angles q with velocity 0 (an
    infeasible q is a :class:`UserError` naming the broken rule); without a start, at a
    feasible start drawn uniformly. Actions are torques Box(-1, 1, (7,)); episodes end on
    success (terminated, ``info["is_success"]``), on the tip leaving the 0.4 sphere
    (terminated, not a success) or after ``horizon`` steps (truncated).
    """

    def __init__(
        self,
        starts: int | None = None,
        starts_seed: int = 0,
        cache: str | Path | None = None,
        horizon: int = 500,
        render_mode: str | None = None,
    ):
        task = make_key_insertion(
            starts=starts, starts_seed=starts_seed, cache=cache, horizon=horizon
        )
        super().__init__(task, render_mode)


@dataclass
class KeyInsertionSettings:
    """The key insertion's options (a run's ``task_options``) and its baselines' constants."""

    #: this task's defaults for the settings of components (docs/paper-settings.md
    #: §7): RC's N_new, N_old, T_B and M for the key
    component_defaults: ClassVar[dict[object, dict[str, object]]] = {
        "rc": {"n_new": 600, "n_old": 300, "walk_steps": 50, "walk_states": 10000},
        "asp-rc": {"n_new": 600, "n_old": 300, "walk_steps": 50, "walk_states": 10000},
        # SG's probe step for the 7 joint angles (docs/paper-settings.md §6)
        SpatialGradient: {"delta": 0.03},
    }

    horizon: int = field(default=500, metadata={"help": "episode length T"})
    starts: int = field(
        default=230_000,
        metadata={"help": "feasible starts of the random walks from the goal (paper: ~230k)"},
    )
    starts_seed: int = field(default=0, metadata={"help": "seed of the random walks"})
    cache: str | None = field(
        default=None,
        metadata={
            "help": "directory of the cached starts (default: $STARTCURRICULUM_CACHE or "
            "~/.cache/startcurriculum)"
        },
    )
    evaluation_size: int = field(
        default=100, metadata={"help": "size of the fixed evaluation subset of the starts"}
    )
    threads: int = field(
        default=1, metadata={"help": "MuJoCo rollout threads per task (1: no pool)"}
    )

    def __post_init__(self) -> None:
        positive("horizon", self.horizon, int)
        positive("starts", self.starts, int)
        positive("evaluation_size", self.evaluation_size, int)
        check_threads(self.threads)
        if self.starts_seed < 0:
            raise UserError(f"starts_seed must be a non-negative integer, got {self.starts_seed}")


@register_task(
    "key-insertion",
    KeyInsertionSettings,
    "the paper's MuJoCo 7-DoF key insertion (§5.3): torques ±1, 9-D site distance < 0.03, "
    "T = 500, starts from random walks out of the lock",
    # docs/paper-settings.md §5, §6: a network PM model's proposals and probe step for the
    # 7 joint angles, refitted every 2 iterations; the learner's batch and discount
    run_defaults={
        "update_every": 2,
        "proposals": 1000,
        "trpo": {"batch_size": 50000, "discount": 0.998, "max_kl": 5e-4, "damping": 5e-3},
    },
)
def make_key_insertion_task(settings: KeyInsertionSettings) -> KeyInsertion:
    return make_key_insertion(
        starts=settings.starts,
        starts_seed=settings.starts_seed,
        cache=settings.cache,
        horizon=settings.horizon,
        threads=settings.threads,
        evaluation_size=settings.evaluation_size,
    )
