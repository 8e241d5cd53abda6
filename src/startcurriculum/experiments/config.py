"""Run configuration: one typed dataclass, saved with every run, complete enough to rerun it.

A run's settings are three kinds, each in one place:

- the task and its own options (``task``, ``task_options``: the fields of the task's
  settings dataclass, see :mod:`startcurriculum.envs.registry`);
- the learner, :class:`~startcurriculum.rl.config.TRPOConfig` under ``trpo``, every field;
- the curriculum: the selector or baseline (``curriculum``) and the PM model
  (``performance``) by their registered names, each with its settings dataclass's fields in a
  block (``selector_options`` or ``baseline_options``, ``performance_options``; see
  :mod:`startcurriculum.registry`), and the evaluation, below.

Defaults have one home each. The library's are the dataclasses' (this one, ``TRPOConfig``,
each component's settings). A task may replace some with its own: run settings and the
learner at its registration (``run_defaults``: the key insertion's l = 2 and 1,000
proposals, the MuJoCo tasks' batch and discount), component settings in its settings
dataclass (``component_defaults``: the key insertion's SG probe step Δ = 0.03, the point
maze's RC N_new = 200). What a run leaves out is filled from the task's, then the library's
defaults, here, at construction (run settings) and in :meth:`TrainConfig.validate`
(component blocks), so the library, the CLI, presets and ``train --from`` agree.
``config.json`` written by earlier versions is read too
(:mod:`startcurriculum.experiments.migrations`).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from startcurriculum.baselines.base import BASELINES
from startcurriculum.curriculum import check_initial_starts, check_uniform_share
from startcurriculum.envs.registry import (
    coerce,
    component_defaults,
    get_task,
    import_task_modules,
    key_name,
    task_options,
)
from startcurriculum.errors import UserError
from startcurriculum.experiments.migrations import migrate
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.registry import Component, Registry
from startcurriculum.rl.config import TRPOConfig
from startcurriculum.selection import SELECTORS

EVAL_PROTOCOLS = ("grid", "paper")


class _TaskDefault(int):
    """The library's default of a run setting that the task may replace with its own (an
    ``int``, so that the field keeps its type): :meth:`TrainConfig.__post_init__` turns it
    into the task's value or a plain ``int``. A value given, even an equal one, is kept."""


class _TaskLearner(TRPOConfig):
    """The library's default learner, which the task's own learner settings replace."""


def task_run_defaults(task: str, imports: list[str] | None = None) -> dict[str, Any]:
    """The run settings task ``task`` sets for itself (its registration's ``run_defaults``;
    ``trpo`` a block of TRPO settings), empty for a task that sets none or is unknown (the
    unknown task is refused by :meth:`TrainConfig.validate`)."""
    if not isinstance(task, str) or not isinstance(imports, (list, type(None))):
        return {}  # refused by name in validate()
    try:
        import_task_modules(imports or [])
        return get_task(task).run_defaults
    except UserError:
        return {}


@dataclass
class TrainConfig:
    """Everything that determines a training run; ``config.json`` in the run directory."""

    task: str = "maze-discrete"
    #: the task's own options (its settings dataclass); every field after :meth:`validate`
    task_options: dict[str, object] = field(default_factory=dict)
    #: modules imported before the task is looked up (tasks registered outside the package)
    imports: list[str] = field(default_factory=list)
    #: the selector or baseline (default: the registry's default selector, SG)
    curriculum: str = field(default_factory=lambda: SELECTORS.default)
    #: the PM model (default: the registry's default, the PMM)
    performance: str = field(default_factory=lambda: PERFORMANCE_MODELS.default)
    iterations: int = 1000
    seed: int = 0
    #: l, iterations between curriculum updates (the task's default, else 5)
    update_every: int = _TaskDefault(5)
    #: ε, the share of uniform starts mixed into the selector's distribution at every update
    #: (:class:`~startcurriculum.StartCurriculum`); 0, the default, is the paper's methods;
    #: "adaptive" sets it to the PM model's mean Ĵ over uniform starts at each update
    uniform_share: float | str = 0.0
    #: the starts before the first curriculum update: "space", the task's initial starts (the
    #: paper's), or "uniform" over the feasible starts (:class:`~startcurriculum.StartCurriculum`)
    initial_starts: str = "space"
    #: the selector's settings (every field after :meth:`validate`); empty for a baseline
    selector_options: dict[str, object] = field(default_factory=dict)
    #: the PM model's settings (every field after :meth:`validate`)
    performance_options: dict[str, object] = field(default_factory=dict)
    #: the baseline's settings (every field after :meth:`validate`); empty for a selector
    baseline_options: dict[str, object] = field(default_factory=dict)
    #: network PM models: proposal states per update (paper §5.2.1; the task's default,
    #: else 100)
    proposals: int = _TaskDefault(100)
    # evaluation: "grid" = the space's fixed evaluation set (every free cell of a grid),
    # eval_rollouts stochastic rollouts each; "paper" = eval_starts uniform random starts,
    # one rollout each (the paper's protocol)
    eval_protocol: str = "grid"
    eval_rollouts: int = 5
    eval_starts: int = 10
    #: a map snapshot every this many iterations (plus iteration 0 and the last)
    map_every: int = 100
    #: a metrics row (evaluation, checkpoint) at every this-many-th curriculum update and at
    #: the end; 1 (every update, the default) is the paper's cadence. Evaluation never
    #: touches training, so a larger value changes no trained number, only the curves'
    #: resolution (and how far back a resume may have to go)
    eval_every: int = 1
    #: episodes stepped side by side while a batch is collected
    parallel_episodes: int = 64
    #: the learner: the task's own settings (the MuJoCo tasks' batch, discount and step
    #: sizes of the paper), else :class:`TRPOConfig`'s defaults. A ``TRPOConfig`` given is
    #: used as it is; a ``trpo`` block in ``config.json`` (or ``--trpo-*`` flags) fills what
    #: it leaves out from the task's, then the library's defaults
    trpo: TRPOConfig = field(default_factory=_TaskLearner)

    def __post_init__(self) -> None:
        """Settings left out take the task's own defaults (:func:`task_run_defaults`): the
        same from the library, the command line, presets and ``train --from``."""
        defaults: dict[str, Any] | None = None
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if type(value) not in (_TaskDefault, _TaskLearner):
                continue
            if defaults is None:
                defaults = task_run_defaults(self.task, self.imports)
            if isinstance(value, _TaskLearner):
                setattr(self, f.name, TRPOConfig(**defaults.get("trpo", {})))
            else:
                setattr(self, f.name, int(defaults.get(f.name, value)))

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
        self._validate_components()
        if self.eval_protocol not in EVAL_PROTOCOLS:
            raise UserError(
                f"unknown evaluation protocol {self.eval_protocol!r}; "
                f"valid are: {', '.join(EVAL_PROTOCOLS)}"
            )
        for name in (
            "iterations",
            "update_every",
            "eval_rollouts",
            "eval_starts",
            "map_every",
            "eval_every",
            "proposals",
            "parallel_episodes",
        ):
            value = getattr(self, name)
            if value <= 0:
                raise UserError(f"{name} must be a positive integer, got {value!r}")
        if self.seed < 0:
            raise UserError(f"seed must be a non-negative integer, got {self.seed!r}")
        try:
            self.uniform_share = check_uniform_share(self.uniform_share)
            self.initial_starts = check_initial_starts(self.initial_starts)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        if self.initial_starts != "space" and self.baseline:
            raise UserError(
                f"initial_starts sets a selector's starts before its first update; "
                f"{self.curriculum} is a baseline that proposes its starts itself (leave it "
                f"at 'space')"
            )
        if self.uniform_share and self.baseline:
            raise UserError(
                f"uniform_share mixes uniform starts into a selector's distribution; "
                f"{self.curriculum} is a baseline that proposes its starts itself (leave it at 0)"
            )
        if not isinstance(self.trpo, TRPOConfig):
            raise UserError("trpo must be a TRPOConfig")
        try:
            self.trpo.validate()
        except ValueError as exc:
            raise UserError(str(exc)) from None
        return self

    @property
    def baseline(self) -> bool:
        """The run's curriculum is a baseline (it proposes starts itself), not a selector."""
        return self.curriculum in BASELINES

    def component(self, kind: str) -> Component[object]:
        """The registered component of ``kind`` ("selector", "performance", "baseline")."""
        if kind == "selector":
            return SELECTORS.get(self.curriculum)
        if kind == "performance":
            return PERFORMANCE_MODELS.get(self.performance)
        if kind == "baseline":
            return BASELINES.get(self.curriculum)
        raise KeyError(kind)

    def _validate_components(self) -> None:
        for block in ("selector_options", "performance_options", "baseline_options"):
            if not isinstance(getattr(self, block), dict):
                raise UserError(f"{block} must be a mapping, got {getattr(self, block)!r}")
        chosen: Registry[Any]
        unused: Registry[Any]
        if self.curriculum in BASELINES:
            chosen, unused = BASELINES, SELECTORS
        elif self.curriculum in SELECTORS:
            chosen, unused = SELECTORS, BASELINES
        else:
            valid = ", ".join([*SELECTORS, *BASELINES])
            raise UserError(f"unknown curriculum {self.curriculum!r}; valid are: {valid}")
        if getattr(self, unused.block):
            raise UserError(
                f"{unused.block} do not apply to curriculum {self.curriculum!r} (a "
                f"{chosen.kind}); its options go in {chosen.block}"
            )
        selector = self._fill(chosen, self.curriculum)
        performance = self._fill(PERFORMANCE_MODELS, self.performance)
        if chosen is BASELINES and "side-map" not in performance.tags:
            maps = [c.name for c in PERFORMANCE_MODELS.components() if "side-map" in c.tags]
            raise UserError(
                f"{self.curriculum} proposes starts itself and uses no PM model; "
                f"--performance {self.performance} does not apply (leave it at "
                f"{' or '.join(maps)})"
            )
        if "ignores-performance" in selector.tags and "from-training" not in performance.tags:
            # A selector that ignores J: a model fit to the training rollouts anyway only
            # records J in the maps (a PMN where the start space has no cells)
            fits = [c.name for c in PERFORMANCE_MODELS.components() if "from-training" in c.tags]
            raise UserError(
                f"{self.curriculum} ignores J, so --performance {self.performance} would be fit "
                f"for nothing; use one fit from the training rollouts: {', '.join(fits)}"
            )

    def _fill(self, registry: Registry[Any], name: str) -> Component[object]:
        """Fill ``registry``'s block with every setting of component ``name``: its defaults,
        the task's defaults for it, then what was given."""
        component = registry.get(name)
        given = getattr(self, registry.block)
        options = {**component_defaults(self.task, name, component.factory), **given}
        setattr(self, registry.block, component.options(options))
        return component

    def to_dict(self) -> dict[str, object]:
        data = dataclasses.asdict(self)
        data["trpo"]["hidden"] = list(self.trpo.hidden)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """A config from its JSON form (current or legacy), unknown keys refused by name."""
        if not isinstance(data, dict):
            raise UserError(f"a run configuration must be a JSON object, got {type(data).__name__}")
        data = migrate(dict(data))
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
        task = data.get("task", cls.task)
        learner = task_run_defaults(task, data.get("imports")).get("trpo", {})
        try:
            trpo_config = TRPOConfig(**{**learner, **trpo})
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


#: the run settings (besides ``trpo``) whose default the task may set (:func:`task_run_defaults`)
TASK_DEFAULTED = tuple(
    f.name for f in dataclasses.fields(TrainConfig) if isinstance(f.default, _TaskDefault)
)


def _resolved_hints() -> dict[str, Any]:
    import typing

    return typing.get_type_hints(TrainConfig)


def config_differences(
    a: Mapping[str, object], b: Mapping[str, object], prefix: str = ""
) -> list[str]:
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
