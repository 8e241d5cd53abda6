"""Tasks by name: a new task is one file that calls :func:`register_task`.

A registration names the task, its factory and its settings dataclass. The dataclass is the
task's whole configuration: its fields (with ``metadata={"help": ...}``) become the task's
command-line options, its values are stored under ``task_options`` in every run's
``config.json``, and nothing else in the package needs to know about it — as Gymnasium keeps
an environment's keyword arguments with its registration::

    @dataclass
    class ChainSettings:
        length: int = field(default=10, metadata={"help": "cells of the chain"})
        horizon: int = 30

    @register_task("chain", ChainSettings, "a 1-D chain, goal at the right end")
    def make_chain(settings: ChainSettings) -> Chain:
        return Chain(settings.length, settings.horizon)

Modules that register tasks outside the package are imported with ``startcurriculum --import
MODULE`` (and recorded in the run's config so that it reruns).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

from startcurriculum.envs.base import VectorTask, check_task
from startcurriculum.errors import UserError
from startcurriculum.registry import build_settings, coerce, jsonable, key_name, parse_text

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = [
    "TASKS",
    "TaskSpec",
    "coerce",
    "component_defaults",
    "get_task",
    "import_task_modules",
    "key_name",
    "make_task",
    "parse_text",
    "register_task",
    "task_options",
]

#: a task factory as registered, ``factory(settings) -> VectorTask``
F = TypeVar("F", bound=Callable[..., VectorTask])


@dataclass(frozen=True)
class TaskSpec:
    """One registered task."""

    name: str
    settings: type[DataclassInstance]
    #: ``factory(settings) -> VectorTask``, called with an instance of ``settings``
    factory: Callable[..., VectorTask]
    description: str = ""
    #: TrainConfig fields (``trpo`` a nested block) that suit the task better than the generic
    #: defaults, e.g. the key insertion's Δ = 0.03 rad: ``train`` starts from them, and any
    #: option given on the command line wins; the run's config.json holds the values used
    run_defaults: dict[str, object] = dataclasses.field(default_factory=dict)

    def fields(self) -> list[dataclasses.Field]:
        return list(dataclasses.fields(self.settings))

    def build_settings(self, options: Mapping[str, object]) -> DataclassInstance:
        """The settings dataclass from ``options`` (missing keys: defaults), checked."""
        return build_settings("task", self.name, self.settings, options, "task_options")

    def make(self, options: Mapping[str, object]) -> VectorTask:
        return check_task(self.factory(self.build_settings(options)))


TASKS: dict[str, TaskSpec] = {}


def register_task(
    name: str,
    settings: type[DataclassInstance],
    description: str = "",
    run_defaults: Mapping[str, object] | None = None,
) -> Callable[[F], F]:
    """Decorator registering ``factory(settings) -> VectorTask`` under ``name``, with the
    task's own defaults of run settings (:attr:`TaskSpec.run_defaults`), if any."""
    if not dataclasses.is_dataclass(settings):
        raise TypeError(f"the settings of task {name!r} must be a dataclass")

    def decorate(factory: F) -> F:
        TASKS[name] = TaskSpec(name, settings, factory, description, dict(run_defaults or {}))
        return factory

    return decorate


def import_task_modules(modules: Iterable[str]) -> None:
    """Import modules that register tasks or other components (selectors, PM models,
    baselines); an unknown module is a one-line error."""
    for module in modules:
        if not isinstance(module, str) or not all(
            part.isidentifier() for part in module.split(".")
        ):
            raise UserError(
                f"cannot import task module {module!r}: not a dotted module name (pkg.module)"
            )
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise UserError(f"cannot import task module {module!r}: {exc}") from None


def get_task(name: str) -> TaskSpec:
    try:
        return TASKS[name]
    except KeyError:
        raise UserError(f"unknown task {name!r}; valid are: {', '.join(TASKS)}") from None


def make_task(name: str, options: Mapping[str, object] | None = None) -> VectorTask:
    """A fresh task ``name`` built from its options."""
    return get_task(name).make(options or {})


def component_defaults(task: str, component: str, factory: object = None) -> dict[str, object]:
    """A task's own defaults for the settings of a selector, PM model or baseline: the
    ``component_defaults`` class attribute of its settings dataclass, keyed by the
    component's registered name (the point maze's ``{"rc": {"n_new": 200, ...}}``) or by its
    class (``factory``; the key insertion's ``{SpatialGradient: {"delta": 0.03}}``), empty
    where it has none."""
    table = getattr(get_task(task).settings, "component_defaults", None) or {}
    entry = table.get(component)
    if entry is None and factory is not None:
        entry = table.get(factory)
    return dict(entry or {})


def task_options(name: str, options: Mapping[str, object]) -> dict[str, object]:
    """Every option of task ``name``, defaults filled in, as JSON-ready values."""
    settings = get_task(name).build_settings(options)
    return {f.name: jsonable(getattr(settings, f.name)) for f in dataclasses.fields(settings)}
