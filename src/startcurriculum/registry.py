"""Components by name: one registry per kind (selectors, PM models, baselines; tasks in
:mod:`startcurriculum.envs.registry`), each entry a name, a factory and a settings dataclass.

The settings dataclass is a component's whole configuration. Its fields (with
``metadata={"help": ...}``) become ``train``'s command-line flags (``--<name>-<field>``, or the
field's ``metadata["flag"]``), its values a block of every run's ``config.json``
(``selector_options``, ``performance_options``, ``baseline_options``), and the report names the
method with the entry's ``label``. A component is therefore one file: its class, its settings
and one decorator::

    @dataclass
    class TopKSettings:
        k: int = field(default=10, metadata={"help": "cells kept"})

    @SELECTORS.register("topk", TopKSettings, "the k cells of highest J")
    class TopK:
        def __init__(self, k: int = 10): ...

Modules registering components outside the package are imported with ``--import MODULE``
(recorded in the run's config so that it reruns). An unknown name is one line listing the valid
ones. This module needs nothing beyond the standard library.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar, cast

from startcurriculum.errors import UserError

if TYPE_CHECKING:
    import numpy as np
    from _typeshed import DataclassInstance

    from startcurriculum.envs.base import VectorTask
    from startcurriculum.episodes import TrajectoryBatch
    from startcurriculum.rl.config import TRPOConfig
    from startcurriculum.rl.policies import ValueFunction
    from startcurriculum.spaces import StartSpace

#: what a registry's components are (a selector, a PM model, a start generator)
T = TypeVar("T")
T_co = TypeVar("T_co", covariant=True)
#: a settings dataclass
S = TypeVar("S", bound="DataclassInstance")
#: a factory as registered (a function, or the component's class itself)
F = TypeVar("F", bound=Callable[..., object])


@dataclass(frozen=True)
class BuildContext:
    """What a PM model or a baseline may need from the run that builds it."""

    #: the run's start space S̄
    space: StartSpace
    seed: int
    #: l, iterations between updates
    update_every: int
    #: the learner's TRPO settings: network widths, batch size
    trpo: TRPOConfig
    #: a fresh instance of the run's task (for walks, self-play, probes)
    make_env: Callable[[], VectorTask]
    #: the learner's critic, for models that read it
    value_fn: ValueFunction | None = None
    #: the run's evaluation task, for models that roll out or probe observations
    env: VectorTask | None = None
    #: the generator's own random stream (baselines)
    rng: np.random.Generator | None = None
    #: runs the learner's current policy once from each of the given starts, outside
    #: training, and returns the episodes: the ground-truth map's rollouts; None where no
    #: learner is at hand
    rollout: Callable[[np.ndarray], TrajectoryBatch] | None = None


@dataclass(frozen=True)
class Component(Generic[T_co]):
    """One registered component."""

    kind: str
    name: str
    settings: type[DataclassInstance]
    factory: Callable[..., T_co]
    description: str = ""
    #: the method's name in reports from the settings (None: the name in capitals)
    label: Callable[[Any], str] | None = None
    #: what a non-default setting adds to the method's name, e.g. " (η=1)" (None: nothing)
    variant: Callable[[Any], str] | None = None
    #: capabilities others check by name: "ignores-performance" (a selector that never reads
    #: J), "planned-length" (a selector whose schedule is tied to the run's planned number of
    #: iterations, so a run cannot be extended), "from-training" (a PM model fit from the
    #: training rollouts alone), "side-map" (a PM model a baseline may keep beside it for its
    #: maps)
    tags: frozenset[str] = frozenset()
    #: a short name for figure titles (the PM model's panel of a map), "" for none
    title: str = ""

    def fields(self) -> list[dataclasses.Field]:
        return list(dataclasses.fields(self.settings))

    def build_settings(self, options: Mapping[str, object]) -> DataclassInstance:
        """The settings dataclass from ``options`` (missing keys: defaults), checked."""
        return build_settings(self.kind, self.name, self.settings, options, f"{self.kind} options")

    def options(self, options: Mapping[str, object]) -> dict[str, object]:
        """Every option, defaults filled in, as JSON-ready values (a config block)."""
        settings = self.build_settings(options)
        return {f.name: jsonable(getattr(settings, f.name)) for f in self.fields()}

    def name_parts(self, options: Mapping[str, object]) -> tuple[str, str]:
        """The report's (label, variant) of the component under ``options``."""
        settings = self.build_settings(options)
        label = self.label(settings) if self.label is not None else self.name.upper()
        return label, self.variant(settings) if self.variant is not None else ""

    def flag(self, field: dataclasses.Field) -> str:
        """The command-line flag of one of its settings."""
        custom = field.metadata.get("flag") if field.metadata else None
        return "--" + (custom or f"{self.name}-{field.name}").replace("_", "-")


class Registry(Generic[T]):
    """The components of one kind (``T``: a selector, a PM model, ...) by name; ``register``
    is a decorator.

    A factory is called ``factory(settings, context)`` (a :class:`BuildContext`), or with the
    settings' fields as keyword arguments where the registry is ``by_fields`` (selectors: the
    class itself is the factory)."""

    def __init__(self, kind: str, block: str, by_fields: bool = False):
        self.kind = kind
        #: the config.json block that holds the chosen component's settings
        self.block = block
        self.by_fields = by_fields
        self._entries: dict[str, Component[T]] = {}
        self._default: str | None = None

    def register(
        self,
        name: str,
        settings: type[DataclassInstance],
        description: str = "",
        label: Callable[[Any], str] | None = None,
        variant: Callable[[Any], str] | None = None,
        tags: tuple[str, ...] = (),
        title: str = "",
        default: bool = False,
    ) -> Callable[[F], F]:
        """Register ``factory`` under ``name`` (a decorator); ``default`` makes it the kind's
        choice where a run names none."""
        if not dataclasses.is_dataclass(settings):
            raise TypeError(f"the settings of {self.kind} {name!r} must be a dataclass")

        def decorate(factory: F) -> F:
            # The registry's kind is the factory's contract (a selector registry holds
            # selector classes); a decorator cannot state it in its signature.
            built = cast(Callable[..., T], factory)
            self._entries[name] = Component(
                self.kind,
                name,
                settings,
                built,
                description,
                label,
                variant,
                frozenset(tags),
                title,
            )
            if default:
                self._default = name
            return factory

        return decorate

    @property
    def default(self) -> str:
        """The name of the kind's default component."""
        if self._default is None:
            raise RuntimeError(f"no {self.kind} is registered as the default")
        return self._default

    def remove(self, name: str) -> None:
        """Unregister ``name`` (a component registered for a while, as tests do)."""
        self._entries.pop(name, None)

    def get(self, name: str) -> Component[T]:
        try:
            return self._entries[name]
        except KeyError:
            raise UserError(
                f"unknown {self.kind} {name!r}; valid are: {', '.join(self._entries)}"
            ) from None

    def build(
        self, name: str, options: Mapping[str, object], context: BuildContext | None = None
    ) -> T:
        """The component ``name`` built from its options."""
        component = self.get(name)
        settings = component.build_settings(options)
        if self.by_fields:
            values = {f.name: getattr(settings, f.name) for f in component.fields()}
            return component.factory(**values)
        return component.factory(settings, context)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def components(self) -> list[Component[T]]:
        return list(self._entries.values())


def build_settings(
    kind: str, name: str, settings: type[S], options: Mapping[str, object], block: str
) -> S:
    """The settings dataclass ``settings`` of the ``kind`` named ``name`` (a task, a selector,
    ...) from ``options`` (missing keys: defaults), each value coerced to its field's type;
    an unknown key, a value of the wrong type or one the dataclass refuses is a one-line
    :class:`UserError` (``block`` names the options in the message about a non-mapping)."""
    if not isinstance(options, dict):
        raise UserError(f"{block} must be a mapping, got {type(options).__name__}")
    names = [f.name for f in dataclasses.fields(settings)]
    unknown = sorted(set(options) - set(names))
    if unknown:
        valid = ", ".join(names) if names else "none"
        raise UserError(
            f"{kind} {name!r} has no option {', '.join(map(key_name, unknown))}; "
            f"its options are: {valid}"
        )
    hints = typing.get_type_hints(settings)
    values = {key: coerce(f"{name} {key}", hints[key], v) for key, v in options.items()}
    try:
        return settings(**values)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, UserError):
            raise
        raise UserError(f"{kind} {name!r}: {exc}") from None


def key_name(key: object) -> str:
    """A key from user input, quoted only where it would not read as one word on one line."""
    text = str(key)
    return text if text.isidentifier() else repr(text)


def jsonable(value: object) -> object:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, tuple):
        return list(value)
    return value


# -- typed values from JSON or the command line --------------------------------------------
def _base_types(annotation: object) -> tuple[list[object], bool]:
    """The non-None members of an annotation and whether None is allowed."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(annotation) if a is not type(None)]
        return members, len(members) < len(typing.get_args(annotation))
    return [annotation], False


def coerce(name: str, annotation: object, value: object) -> object:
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


def parse_text(name: str, annotation: object, text: str) -> object:
    """A command-line string as the annotated type (see :func:`coerce`)."""
    members, optional = _base_types(annotation)
    for kind in members:  # the first member the text reads as (``float | str``: a number first)
        try:
            value = _parse_one(kind, text)
        except ValueError:
            continue
        return coerce(name, annotation, value)
    kind = members[0]
    origin = typing.get_origin(kind) or kind
    names: dict[object, str] = {bool: "true or false", int: "an integer", float: "a number"}
    expected = names.get(kind, "comma-separated integers" if origin is tuple else str(kind))
    raise UserError(f"{name} must be {expected}, got {text!r}")


def _parse_one(kind: object, text: str) -> object:
    """``text`` as one type of an annotation; ValueError where it does not read as one."""
    origin = typing.get_origin(kind) or kind
    if kind is bool:
        lowered = text.lower()
        if lowered not in ("true", "false", "1", "0", "yes", "no"):
            raise ValueError(text)
        return lowered in ("true", "1", "yes")
    if kind is int:
        return int(text)
    if kind is float:
        return float(text)
    if origin is tuple:
        return tuple(int(part) for part in text.split(","))
    return text
