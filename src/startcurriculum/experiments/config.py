"""Run configuration: one typed dataclass, saved with every run, complete enough to rerun it.

A run's settings are three kinds, each in one place:

- the task and its own options (``task``, ``task_options``: the fields of the task's
  settings dataclass, see :mod:`startcurriculum.envs.registry`);
- the learner, :class:`~startcurriculum.rl.config.TRPOConfig` under ``trpo``, every field;
- the curriculum (selector, PM model, their parameters) and the evaluation, below.

``config.json`` written by earlier versions (maze options at the top level, a ``learner``
block) is read too: :meth:`TrainConfig.from_dict` moves those keys where they live now.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from startcurriculum.envs.registry import (
    coerce,
    get_task,
    import_task_modules,
    key_name,
    task_options,
)
from startcurriculum.errors import UserError
from startcurriculum.performance.map import PMM_UNVISITED
from startcurriculum.rl.config import TRPOConfig

CURRICULA = ("ust", "gs", "spcrl", "tpg", "sg")
BASELINE_NAMES = ("rc", "asp", "asp-rc", "sagg-riac")
PERFORMANCE_MODELS = ("pmm", "truth", "visited", "pmn", "critic")
EVAL_PROTOCOLS = ("grid", "paper")

#: keys of configs written before task options and TRPOConfig had their own blocks
_LEGACY_TASK_KEYS = ("layout", "horizon", "asymmetric", "asymmetry")


@dataclass
class TrainConfig:
    """Everything that determines a training run; ``config.json`` in the run directory."""

    task: str = "maze-discrete"
    #: the task's own options (its settings dataclass); every field after :meth:`validate`
    task_options: dict[str, Any] = field(default_factory=dict)
    #: modules imported before the task is looked up (tasks registered outside the package)
    imports: list[str] = field(default_factory=list)
    curriculum: str = "sg"
    performance: str = "pmm"
    iterations: int = 1000
    seed: int = 0
    update_every: int = 5
    # performance models
    truth_rollouts: int = 10
    #: pin the PMM's goal cell to this value (None: the released code's 0, see PerformanceMap)
    pmm_goal_value: float | None = None
    #: what a PMM cell unvisited since the last refit reads: "zero" (the paper's) or "keep"
    pmm_unvisited: str = "zero"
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
    # evaluation: "grid" = the space's fixed evaluation set (every free cell of a grid),
    # eval_rollouts stochastic rollouts each; "paper" = eval_starts uniform random starts,
    # one rollout each (the paper's protocol)
    eval_protocol: str = "grid"
    eval_rollouts: int = 5
    eval_starts: int = 10
    #: a map snapshot every this many iterations (plus iteration 0 and the last)
    map_every: int = 100
    #: episodes stepped side by side while a batch is collected
    parallel_episodes: int = 64
    trpo: TRPOConfig = field(default_factory=TRPOConfig)

    def validate(self) -> TrainConfig:
        """Check every setting and fill ``task_options`` with the task's defaults; a mistake
        is a one-line :class:`UserError`. Returns self."""
        hints = {f.name: f.type for f in dataclasses.fields(self)}
        del hints["trpo"]
        resolved = _resolved_hints()
        for name in hints:
            if name not in ("task_options", "imports"):
                setattr(self, name, coerce(name, resolved[name], getattr(self, name)))
        if not isinstance(self.imports, list) or not all(isinstance(m, str) for m in self.imports):
            raise UserError(f"imports must be a list of module names, got {self.imports!r}")
        import_task_modules(self.imports)
        get_task(self.task)
        self.task_options = task_options(self.task, self.task_options)
        from startcurriculum.experiments.components import BASELINES

        baselines = tuple(BASELINES)
        curricula = (*CURRICULA, *baselines)
        if self.curriculum not in curricula:
            raise UserError(
                f"unknown curriculum {self.curriculum!r}; valid are: {', '.join(curricula)}"
            )
        if self.performance not in PERFORMANCE_MODELS:
            raise UserError(
                f"unknown performance model {self.performance!r}; "
                f"valid are: {', '.join(PERFORMANCE_MODELS)}"
            )
        if self.curriculum in baselines and self.performance != "pmm":
            raise UserError(
                f"{self.curriculum} proposes starts itself and uses no PM model; "
                f"--performance {self.performance} does not apply (leave it at pmm)"
            )
        if self.curriculum == "ust" and self.performance not in ("pmm", "pmn"):
            # UST ignores J; a PMM or PMN, fit to the training rollouts anyway, only records
            # it in the maps (a PMN where the start space has no cells, e.g. the key insertion)
            raise UserError(
                f"ust ignores J, so --performance {self.performance} would be fit for nothing; "
                "leave it at pmm (or pmn on a start space without cells)"
            )
        if self.eval_protocol not in EVAL_PROTOCOLS:
            raise UserError(
                f"unknown evaluation protocol {self.eval_protocol!r}; "
                f"valid are: {', '.join(EVAL_PROTOCOLS)}"
            )
        for name in (
            "iterations",
            "update_every",
            "truth_rollouts",
            "eval_rollouts",
            "eval_starts",
            "map_every",
            "proposals",
            "pmn_fit_iters",
            "parallel_episodes",
        ):
            value = getattr(self, name)
            if value <= 0:
                raise UserError(f"{name} must be a positive integer, got {value!r}")
        if not self.tpg_temperature > 0:
            raise UserError(f"tpg_temperature (η) must be positive, got {self.tpg_temperature!r}")
        if not self.sg_delta > 0:
            raise UserError(f"sg_delta (Δ) must be positive, got {self.sg_delta!r}")
        if not 0 <= self.gs_low < self.gs_high <= 1:
            raise UserError(
                f"GS needs 0 <= gs_low < gs_high <= 1, got {self.gs_low}, {self.gs_high}"
            )
        if self.pmm_goal_value is not None and not 0 <= self.pmm_goal_value <= 1:
            raise UserError(f"pmm_goal_value must lie in [0, 1], got {self.pmm_goal_value!r}")
        if self.pmm_unvisited not in PMM_UNVISITED:
            raise UserError(
                f"pmm_unvisited must be one of {', '.join(PMM_UNVISITED)}, "
                f"got {self.pmm_unvisited!r}"
            )
        if self.seed < 0:
            raise UserError(f"seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.trpo, TRPOConfig):
            raise UserError("trpo must be a TRPOConfig")
        try:
            self.trpo.validate()
        except ValueError as exc:
            raise UserError(str(exc)) from None
        return self

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["trpo"]["hidden"] = list(self.trpo.hidden)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """A config from its JSON form (current or legacy), unknown keys refused by name."""
        if not isinstance(data, dict):
            raise UserError(f"a run configuration must be a JSON object, got {type(data).__name__}")
        data = _migrate(dict(data))
        trpo = data.pop("trpo", {})
        if not isinstance(trpo, dict):
            raise UserError(f"trpo must be a mapping of TRPO settings, got {trpo!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise UserError(
                f"unknown config keys: {', '.join(map(key_name, sorted(unknown)))}; "
                f"valid are: {', '.join(sorted(known))}"
            )
        trpo_known = {f.name for f in dataclasses.fields(TRPOConfig)}
        if set(trpo) - trpo_known:
            raise UserError(
                f"unknown trpo keys: {', '.join(map(key_name, sorted(set(trpo) - trpo_known)))}; "
                f"valid are: {', '.join(sorted(trpo_known))}"
            )
        try:
            trpo_config = TRPOConfig(**trpo)
        except (TypeError, ValueError) as exc:
            raise UserError(str(exc)) from None
        return cls(**data, trpo=trpo_config)

    def save(self, path: Path) -> None:
        from startcurriculum.experiments.rundir import atomic_write

        text = json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"
        atomic_write(path, lambda handle: handle.write(text), binary=False)

    @classmethod
    def load(cls, path: Path) -> TrainConfig:
        try:
            data = json.loads(Path(path).read_text())
            return cls.from_dict(data).validate()
        except UserError as exc:
            raise UserError(f"{path} is not a valid run configuration: {exc}") from None
        except (OSError, ValueError, TypeError) as exc:
            raise UserError(f"{path} is not a valid run configuration: {exc}") from None


def _resolved_hints() -> dict[str, Any]:
    import typing

    return typing.get_type_hints(TrainConfig)


def _migrate(data: dict[str, Any]) -> dict[str, Any]:
    """Move the keys of configs written before version 0.2 to where they live now: maze
    options into ``task_options`` (those the task has; the discrete maze never had an
    asymmetry), ``learner`` into ``trpo`` and ``parallel_episodes``."""
    legacy = {key: data.pop(key) for key in _LEGACY_TASK_KEYS if key in data}
    if legacy:
        imports = data.get("imports", [])
        if isinstance(imports, list):
            import_task_modules(str(m) for m in imports)
        options = dict(data.get("task_options", {}))
        task = data.get("task", "maze-discrete")
        names = {f.name for f in get_task(task).fields()} if isinstance(task, str) else set()
        for key, value in legacy.items():
            if key in names:
                options.setdefault(key, value)
            elif key == "asymmetric" and value:
                raise UserError(f"asymmetric dynamics are not an option of task {task!r}")
        data["task_options"] = options
    if "learner" in data:
        learner = dict(data.pop("learner"))
        if "parallel_episodes" in learner:
            data.setdefault("parallel_episodes", learner.pop("parallel_episodes"))
        data["trpo"] = {**learner, **data.get("trpo", {})}
    return data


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
