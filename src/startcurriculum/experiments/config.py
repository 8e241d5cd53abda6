"""Run configuration: one typed dataclass, saved with every run, complete enough to rerun it."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from startcurriculum.errors import UserError

CURRICULA = ("ust", "gs", "spcrl", "tpg", "sg")
PERFORMANCE_MODELS = ("pmm", "truth", "visited", "pmn", "critic")
EVAL_PROTOCOLS = ("grid", "paper")


@dataclass
class LearnerConfig:
    """TRPO's settings (paper Table 1; reference §8–§9). Mirrors ``rl.trpo.TRPOConfig``."""

    batch_size: int = 3200
    max_kl: float = 5e-4
    damping: float = 5e-3
    hidden: tuple[int, ...] = (64, 64, 64)
    discount: float = 1.0
    gae_lambda: float = 0.95
    cg_iters: int = 10
    line_search_steps: int = 10
    accept_ratio: float = 0.1
    critic_iters: int = 25
    normalize_advantages: bool = True
    parallel_episodes: int = 64


@dataclass
class TrainConfig:
    """Everything that determines a training run; ``config.json`` in the run directory."""

    task: str = "maze-discrete"
    curriculum: str = "sg"
    performance: str = "pmm"
    iterations: int = 1000
    seed: int = 0
    update_every: int = 5
    layout: str | None = None
    horizon: int = 100
    #: continuous maze: non-positive acceleration components scaled by ``asymmetry`` (Fig. 5b)
    asymmetric: bool = False
    asymmetry: float = 0.25
    # performance models
    truth_rollouts: int = 10
    #: pin the PMM's goal cell to this value (None: the released code's 0, see PerformanceMap)
    pmm_goal_value: float | None = None
    # selectors
    gs_low: float = 0.1
    gs_high: float = 0.9
    tpg_temperature: float = 0.2
    tpg_positive_only: bool = True
    sg_half_one_sided: bool = True
    # network PM models: proposals per update and SG's probe step Δ (paper §5.2.1)
    proposals: int = 100
    sg_delta: float = 1.0
    pmn_fit_iters: int = 25
    # evaluation: "grid" = every free cell, eval_rollouts stochastic rollouts each;
    # "paper" = eval_starts uniform random starts, one rollout each (the paper's protocol)
    eval_protocol: str = "grid"
    eval_rollouts: int = 5
    eval_starts: int = 10
    map_every: int = 100
    learner: LearnerConfig = field(default_factory=LearnerConfig)

    def validate(self) -> TrainConfig:
        from startcurriculum.experiments.tasks import BASELINES, TASKS

        if self.task not in TASKS:
            raise UserError(f"unknown task {self.task!r}; valid are: {', '.join(TASKS)}")
        curricula = (*CURRICULA, *BASELINES)
        if self.curriculum not in curricula:
            raise UserError(
                f"unknown curriculum {self.curriculum!r}; valid are: {', '.join(curricula)}"
            )
        if self.performance not in PERFORMANCE_MODELS:
            raise UserError(
                f"unknown performance model {self.performance!r}; "
                f"valid are: {', '.join(PERFORMANCE_MODELS)}"
            )
        if self.eval_protocol not in EVAL_PROTOCOLS:
            raise UserError(
                f"unknown evaluation protocol {self.eval_protocol!r}; "
                f"valid are: {', '.join(EVAL_PROTOCOLS)}"
            )
        for name in (
            "iterations",
            "update_every",
            "horizon",
            "truth_rollouts",
            "eval_rollouts",
            "eval_starts",
            "map_every",
            "proposals",
            "pmn_fit_iters",
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or value <= 0:
                raise UserError(f"{name} must be a positive integer, got {value!r}")
        if not self.tpg_temperature > 0:
            raise UserError(f"tpg_temperature (η) must be positive, got {self.tpg_temperature!r}")
        if not self.sg_delta > 0:
            raise UserError(f"sg_delta (Δ) must be positive, got {self.sg_delta!r}")
        if not 0 < self.asymmetry <= 1:
            raise UserError(f"asymmetry must lie in (0, 1], got {self.asymmetry!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise UserError(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.learner.batch_size <= 0:
            raise UserError(f"batch_size must be positive, got {self.learner.batch_size}")
        return self

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["learner"]["hidden"] = list(self.learner.hidden)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        data = dict(data)
        learner = dict(data.pop("learner", {}))
        if "hidden" in learner:
            learner["hidden"] = tuple(learner["hidden"])
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise UserError(f"unknown config keys: {', '.join(sorted(unknown))}")
        return cls(**data, learner=LearnerConfig(**learner))

    def save(self, path: Path) -> None:
        from startcurriculum.experiments.rundir import atomic_write

        text = json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"
        atomic_write(path, lambda handle: handle.write(text), binary=False)

    @classmethod
    def load(cls, path: Path) -> TrainConfig:
        try:
            data = json.loads(path.read_text())
            return cls.from_dict(data)
        except (ValueError, TypeError) as exc:
            raise UserError(f"{path} is not a valid run configuration: {exc}") from None


def config_differences(a: dict[str, Any], b: dict[str, Any], prefix: str = "") -> list[str]:
    """The settings in which two config dicts differ, as readable "key (old there, new now)"."""
    keys = sorted(set(a) | set(b))
    out: list[str] = []
    for key in keys:
        va, vb = a.get(key), b.get(key)
        if isinstance(va, dict) and isinstance(vb, dict):
            out += config_differences(va, vb, prefix=f"{prefix}{key}.")
        elif va != vb:
            out.append(f"{prefix}{key} ({va!r} there, {vb!r} now)")
    return out
