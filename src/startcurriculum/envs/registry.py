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
import types
import typing
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from startcurriculum.envs.base import VectorTask, check_task
from startcurriculum.errors import UserError


@dataclass(frozen=True)
class TaskSpec:
    """One registered task."""

    name: str
    settings: type
    factory: Callable[[Any], VectorTask]
    description: str = ""
    #: TrainConfig fields (``trpo`` a nested block) that suit the task better than the generic
    #: defaults, e.g. the key insertion's Δ = 0.03 rad: ``train`` starts from them, and any
    #: option given on the command line wins; the run's config.json holds the values used
    run_defaults: dict[str, Any] = dataclasses.field(default_factory=dict)

    def fields(self) -> list[dataclasses.Field]:
        return list(dataclasses.fields(self.settings))

    def build_settings(self, options: dict[str, Any]) -> Any:
        """The settings dataclass from ``options`` (missing keys: defaults), checked."""
        if not isinstance(options, dict):
            raise UserError(f"task_options must be a mapping, got {type(options).__name__}")
        names = [f.name for f in self.fields()]
        unknown = sorted(set(options) - set(names))
        if unknown:
            valid = ", ".join(names) if names else "none"
            raise UserError(
                f"task {self.name!r} has no option {', '.join(map(key_name, unknown))}; "
                f"its options are: {valid}"
            )
        hints = typing.get_type_hints(self.settings)
        values = {key: coerce(f"{self.name} {key}", hints[key], v) for key, v in options.items()}
        try:
            return self.settings(**values)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, UserError):
                raise
            raise UserError(f"task {self.name!r}: {exc}") from None

    def make(self, options: dict[str, Any]) -> VectorTask:
        return check_task(self.factory(self.build_settings(options)))


TASKS: dict[str, TaskSpec] = {}


def register_task(
    name: str, settings: type, description: str = "", run_defaults: dict[str, Any] | None = None
) -> Callable[[Callable[[Any], VectorTask]], Callable[[Any], VectorTask]]:
    """Decorator registering ``factory(settings) -> VectorTask`` under ``name``, with the
    task's own defaults of run settings (:attr:`TaskSpec.run_defaults`), if any."""
    if not dataclasses.is_dataclass(settings):
        raise TypeError(f"the settings of task {name!r} must be a dataclass")

    def decorate(factory: Callable[[Any], VectorTask]) -> Callable[[Any], VectorTask]:
        TASKS[name] = TaskSpec(name, settings, factory, description, dict(run_defaults or {}))
        return factory

    return decorate


def import_task_modules(modules: Iterable[str]) -> None:
    """Import modules that register tasks; an unknown module is a one-line error."""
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


def make_task(name: str, options: dict[str, Any] | None = None) -> VectorTask:
    """A fresh task ``name`` built from its options."""
    return get_task(name).make(options or {})


def task_options(name: str, options: dict[str, Any]) -> dict[str, Any]:
    """Every option of task ``name``, defaults filled in, as JSON-ready values."""
    settings = get_task(name).build_settings(options)
    return {f.name: _jsonable(getattr(settings, f.name)) for f in dataclasses.fields(settings)}


def key_name(key: object) -> str:
    """A key from user input, quoted only where it would not read as one word on one line."""
    text = str(key)
    return text if text.isidentifier() else repr(text)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, tuple):
        return list(value)
    return value


# -- typed values from JSON or the command line --------------------------------------------
def _base_types(annotation: Any) -> tuple[list[Any], bool]:
    """The non-None members of an annotation and whether None is allowed."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(annotation) if a is not type(None)]
        return members, len(members) < len(typing.get_args(annotation))
    return [annotation], False


def coerce(name: str, annotation: Any, value: Any) -> Any:
    """``value`` as the annotated type (int, float, bool, str, Path, tuple[int, ...] and
    ``X | None``), or a one-line :class:`UserError` saying what was expected."""
    members, optional = _base_types(annotation)
    if value is None:
        if optional:
            return None
        raise UserError(f"{name} may not be null")
    for kind in members:
        origin = typing.get_origin(kind) or kind
        if kind is bool:
            if isinstance(value, bool):
                return value
        elif kind is int:
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        elif kind is float:
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return float(value)
        elif kind in (str, Path):
            if isinstance(value, (str, Path)):
                return str(value) if kind is str else Path(value)
        elif origin is tuple:
            if isinstance(value, (list, tuple)) and all(
                isinstance(v, int) and not isinstance(v, bool) for v in value
            ):
                return tuple(value)
        else:
            return value
    expected = " or ".join(getattr(k, "__name__", str(k)) for k in members)
    raise UserError(f"{name} must be {expected}{' or null' if optional else ''}, got {value!r}")


def parse_text(name: str, annotation: Any, text: str) -> Any:
    """A command-line string as the annotated type (see :func:`coerce`)."""
    members, optional = _base_types(annotation)
    kind = members[0]
    origin = typing.get_origin(kind) or kind
    try:
        if kind is bool:
            lowered = text.lower()
            if lowered not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError
            value: Any = lowered in ("true", "1", "yes")
        elif kind is int:
            value = int(text)
        elif kind is float:
            value = float(text)
        elif origin is tuple:
            value = tuple(int(part) for part in text.split(","))
        else:
            value = text
    except ValueError:
        expected = {bool: "true or false", int: "an integer", float: "a number"}.get(
            kind, "comma-separated integers" if origin is tuple else str(kind)
        )
        raise UserError(f"{name} must be {expected}, got {text!r}") from None
    return coerce(name, annotation, value)
