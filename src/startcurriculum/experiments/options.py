"""``train``'s options, generated from the dataclasses they set.

Each option names one setting: a :class:`TrainConfig` field, a
:class:`~startcurriculum.rl.config.TRPOConfig` field, or a field of the settings dataclass of a
registered task, selector, PM model or baseline (so a new component brings its options with its
registration). Options default
to "not given": what is not on the command line comes from ``--from CONFIG`` or the
dataclasses' defaults, which the help shows.
"""

from __future__ import annotations

import argparse
import dataclasses
import typing
from dataclasses import dataclass
from typing import Any

from startcurriculum.baselines.base import BASELINES
from startcurriculum.curriculum import INITIAL_STARTS
from startcurriculum.envs.registry import TASKS, parse_text
from startcurriculum.errors import UserError
from startcurriculum.experiments.config import EVAL_PROTOCOLS, TASK_DEFAULTED, TrainConfig
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.registry import Component, Registry
from startcurriculum.rl.config import TRPOConfig
from startcurriculum.selection import SELECTORS

#: option scopes of components: the registries, keyed by the config field that names the one
#: a run uses
_COMPONENT_SCOPES: dict[str, tuple[Registry, str]] = {
    "selector": (SELECTORS, "curriculum"),
    "baseline": (BASELINES, "curriculum"),
    "performance": (PERFORMANCE_MODELS, "performance"),
}


@dataclass(frozen=True)
class Option:
    flag: str
    #: "run" (TrainConfig), "trpo" (TRPOConfig), "task", or a component's kind ("selector",
    #: "baseline", "performance": then ``key`` is the flag, shared by the components that
    #: have it)
    scope: str
    key: str
    help: str
    choices: tuple[str, ...] | None = None
    #: a flag that stores this value (bools), None for an option with an argument
    constant: object = None


_RUN_HELP = {
    "task": "the task to train on",
    "curriculum": "start selector, or a baseline that proposes starts itself",
    "performance": "performance measure model J (pmn: a network on s̄; critic: TRPO's value "
    "function probed at zero velocity)",
    "iterations": "TRPO iterations (with --resume: a larger value extends a finished run)",
    "seed": "random seed",
    "update_every": "l: iterations between PM updates, evaluations and metrics rows",
    "proposals": "network PM models: proposal starts per update",
    "uniform_share": "ε: share of uniform starts mixed into the selector's distribution, "
    "p = (1 − ε)·p_selector + ε·uniform (0: the paper's methods), or 'adaptive': ε = the PM "
    "model's mean Ĵ over uniform starts at each update",
    "initial_starts": "starts before the first curriculum update: space (the task's initial "
    "starts, e.g. a maze's goal cell; the paper's) or uniform over the feasible starts",
    "eval_protocol": "grid: the space's fixed evaluation set × --eval-rollouts; paper: "
    "--eval-starts random starts, one rollout each",
    "eval_rollouts": "rollouts per evaluation start (grid protocol)",
    "eval_starts": "random evaluation starts (paper protocol)",
    "map_every": "a map snapshot every this many iterations",
    "eval_every": "a metrics row (evaluation, checkpoint) every this many curriculum updates "
    "(1: every update, the paper's)",
    "parallel_episodes": "episodes stepped side by side while collecting a batch",
}
_CHOICES = {
    "curriculum": (*SELECTORS, *BASELINES),
    "performance": tuple(PERFORMANCE_MODELS),
    "eval_protocol": EVAL_PROTOCOLS,
    "initial_starts": INITIAL_STARTS,
}
_TRPO_HELP = {
    "batch_size": "environment steps per TRPO iteration (whole episodes)",
    "max_kl": "TRPO's trust region: max mean KL per update",
    "damping": "Fisher damping",
    "discount": "γ",
    "gae_lambda": "GAE's λ",
    "hidden": "hidden layer sizes of policy and critic, comma separated",
    "cg_iters": "conjugate-gradient steps",
    "critic_iters": "critic L-BFGS iterations",
    "fisher_subsample": "Fisher-vector products on every k-th sample (1: all, the paper's)",
}


def _flag(key: str) -> str:
    return "--" + key.replace("_", "-")


def train_options() -> list[Option]:
    """Every config-backed option of ``train``, tasks registered so far included."""
    options = [Option("--task", "run", "task", _RUN_HELP["task"], tuple(TASKS))]
    options += [
        Option(_flag(key), "run", key, _RUN_HELP[key], _CHOICES.get(key))
        for key in _RUN_HELP
        if key != "task"
    ]
    options += [Option(_flag(key), "trpo", key, text) for key, text in _TRPO_HELP.items()]
    options.append(
        Option(
            "--no-learn-std",
            "trpo",
            "learn_std",
            "hold the learner's Gaussian action noise at σ = 1 (its log-std untrained; the "
            "paper trains it; ASP's Alice keeps training hers)",
            constant=False,
        )
    )
    options += _component_options()
    seen: dict[str, Option] = {}
    for spec in TASKS.values():
        for f in spec.fields():
            if f.name in seen:
                continue
            default = f.default
            text = _task_help(f.name)
            if isinstance(default, bool):
                flag = _flag(f.name) if not default else "--no-" + f.name.replace("_", "-")
                if default:  # the switch turns off what the help describes
                    text = f"turn off (on by default): {text}"
                seen[f.name] = Option(flag, "task", f.name, text, constant=not default)
            else:
                choices = f.metadata.get("choices") if f.metadata else None
                seen[f.name] = Option(
                    _flag(f.name), "task", f.name, text, tuple(choices) if choices else None
                )
    return options + list(seen.values())


def _task_help(key: str) -> str:
    """The help of a task option: one text, or each owner's where their texts differ (a
    layout's character is a cell of a grid maze but a block of a MuJoCo maze)."""
    texts = _task_helps(key)
    if len(texts) == 1:
        return next(iter(texts))
    return "; ".join(f"{', '.join(names)}: {text}" for text, names in texts.items())


def _task_helps(key: str) -> dict[str, list[str]]:
    """The help texts of task option ``key``, each with the tasks that give it."""
    texts: dict[str, list[str]] = {}
    for name in _task_owners(key):
        field_ = next(f for f in TASKS[name].fields() if f.name == key)
        text = field_.metadata.get("help", "") if field_.metadata else ""
        texts.setdefault(text, []).append(name)
    return texts


def _task_set(scope: str, key: str) -> bool:
    """Whether some task sets its own default of run setting ``key`` (``trpo`` scope: of the
    learner's)."""
    for spec in TASKS.values():
        table = spec.run_defaults.get("trpo", {}) if scope == "trpo" else spec.run_defaults
        if isinstance(table, dict) and key in table:
            return True
    return False


def _component_options() -> list[Option]:
    """One option per flag of the components' settings (a flag shared by several components,
    such as ``--truth-rollouts``, once)."""
    seen: dict[str, Option] = {}
    for scope, (registry, _) in _COMPONENT_SCOPES.items():
        for component in registry.components():
            for f in component.fields():
                flag = component.flag(f)
                if flag in seen:
                    continue
                text = f.metadata.get("help", "") if f.metadata else ""
                if isinstance(f.default, bool):
                    seen[flag] = Option(flag, scope, flag, text, constant=not f.default)
                else:
                    choices = f.metadata.get("choices") if f.metadata else None
                    seen[flag] = Option(
                        flag, scope, flag, text, tuple(choices) if choices else None
                    )
    return list(seen.values())


def _component_owners(scope: str, flag: str) -> list[tuple[Component, dataclasses.Field]]:
    registry, _ = _COMPONENT_SCOPES[scope]
    return [
        (component, f)
        for component in registry.components()
        for f in component.fields()
        if component.flag(f) == flag
    ]


def _defaults() -> dict[tuple[str, str], Any]:
    run = TrainConfig()
    trpo = TRPOConfig()
    out: dict[tuple[str, str], Any] = {}
    for f in dataclasses.fields(run):
        out["run", f.name] = getattr(run, f.name)
    for f in dataclasses.fields(trpo):
        out["trpo", f.name] = getattr(trpo, f.name)
    return out


def _task_owners(key: str) -> list[str]:
    return [name for name, spec in TASKS.items() if key in {f.name for f in spec.fields()}]


def _task_defaults(key: str) -> str:
    """The default of a task option: one value, or one per task where they differ."""
    values: dict[str, Any] = {}
    for name in _task_owners(key):
        field_ = next(f for f in TASKS[name].fields() if f.name == key)
        if field_.default is not dataclasses.MISSING:
            values[name] = field_.default
    if not values or all(v is None for v in values.values()):
        return ""
    if len({repr(v) for v in values.values()}) == 1:
        return str(next(iter(values.values())))
    return ", ".join(f"{v} for {name}" for name, v in values.items())


def add_train_options(parser: argparse.ArgumentParser) -> None:
    """Add every config-backed option to ``parser``; each stores into ``dest`` "scope:key"."""
    defaults = _defaults()
    for option in train_options():
        dest = f"{option.scope}:{option.key}"
        if option.scope in _COMPONENT_SCOPES:
            owners = _component_owners(option.scope, option.key)
            text = f"{option.help} [{', '.join(c.name for c, _ in owners)}]"
            default = owners[0][1].default
            if option.constant is None and default is not None:
                text += f" (default: {default}, or the task's own)"
        elif option.scope == "task":
            tasks = ", ".join(_task_owners(option.key))
            per_task = len(_task_helps(option.key)) > 1  # the help names the tasks itself
            text = option.help if per_task else f"{option.help} [{tasks}]"
            shown = _task_defaults(option.key)
            if option.constant is None and shown and "default" not in option.help:
                text += f" (default: {shown})"
        else:
            default = defaults[option.scope, option.key]
            shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
            if option.constant is not None or default is None:
                text = option.help  # a switch, or a setting that is off unless given
            elif _task_set(option.scope, option.key):
                text = f"{option.help} (default: {shown}, or the task's own)"
            else:
                text = f"{option.help} (default: {shown})"
        if option.constant is not None:
            parser.add_argument(
                option.flag,
                dest=dest,
                action="store_const",
                const=option.constant,
                default=argparse.SUPPRESS,
                help=text,
            )
        else:
            parser.add_argument(
                option.flag,
                dest=dest,
                default=argparse.SUPPRESS,
                choices=option.choices,
                metavar=None
                if option.choices
                else option.key.lstrip("-").replace("-", "_").upper(),
                help=text,
            )


def _set_component_option(data: dict[str, Any], scope: str, flag: str, value: Any) -> None:
    """Put a component option's value into the block of the run's own component."""
    registry, name_key = _COMPONENT_SCOPES[scope]
    name = data[name_key]
    owners = _component_owners(scope, flag)
    match = [(component, f) for component, f in owners if component.name == name]
    if not match:
        others = ", ".join(component.name for component, _ in owners)
        raise UserError(f"{flag} is an option of {others}, not of --{name_key} {name}")
    component, f = match[0]
    hints = typing.get_type_hints(component.settings)
    parsed = value if not isinstance(value, str) else parse_text(flag, hints[f.name], value)
    block = dict(data.get(registry.block) or {})
    block[f.name] = list(parsed) if isinstance(parsed, tuple) else parsed
    data[registry.block] = block


def config_from_args(args: argparse.Namespace, base: TrainConfig | None = None) -> TrainConfig:
    """A validated config: ``base`` (or the defaults) with the options that were given."""
    config = base if base is not None else TrainConfig()
    # the config's JSON form, edited in place: its nested blocks are plain dicts
    data: dict[str, Any] = config.to_dict()
    if base is None:
        # what a task may set for itself is left out, for the chosen task to fill
        # (TrainConfig.__post_init__): only the options given stay
        for key in TASK_DEFAULTED:
            data.pop(key)
        data["trpo"] = {}
    given = {key: value for key, value in vars(args).items() if ":" in key}
    run_hints = typing.get_type_hints(TrainConfig)
    trpo_hints = typing.get_type_hints(TRPOConfig)
    task_values: dict[str, str] = {}
    component_values: list[tuple[str, str, Any]] = []
    for dest, value in given.items():
        scope, key = dest.split(":", 1)
        if scope == "task":
            task_values[key] = value
            continue
        if scope in _COMPONENT_SCOPES:
            component_values.append((scope, key, value))
            continue
        hints = run_hints if scope == "run" else trpo_hints
        # a switch stores its constant; an option with an argument a string to parse
        parsed = value if not isinstance(value, str) else parse_text(_flag(key), hints[key], value)
        if scope == "run":
            data[key] = parsed
        else:
            data["trpo"][key] = list(parsed) if isinstance(parsed, tuple) else parsed
    task = data["task"]
    if "run:task" in given and base is not None and given["run:task"] != base.task:
        data["task_options"] = {}  # another task: the base's options do not apply
    if base is not None:
        # another component (or task, whose defaults they hold): the base's settings of it
        # do not apply
        if data["curriculum"] != base.curriculum or task != base.task:
            data["selector_options"], data["baseline_options"] = {}, {}
        if data["performance"] != base.performance or task != base.task:
            data["performance_options"] = {}
    for scope, flag, value in component_values:
        _set_component_option(data, scope, flag, value)
    if task_values:
        spec = TASKS[task]
        fields = {f.name: f for f in spec.fields()}
        hints = typing.get_type_hints(spec.settings)
        for key, value in task_values.items():
            if key not in fields:
                owners = ", ".join(_task_owners(key))
                raise UserError(
                    f"{_flag(key)} is an option of {owners}, not of {task}; "
                    f"{task}'s options are: {', '.join(_flag(k) for k in fields) or 'none'}"
                )
            data["task_options"][key] = (
                value if not isinstance(value, str) else parse_text(_flag(key), hints[key], value)
            )
    try:
        return TrainConfig.from_dict(data).validate()
    except UserError as exc:
        # Name the flag of the setting the message is about ("seed must be ..." → --seed).
        message = str(exc)
        for dest in given:
            key = dest.split(":", 1)[1]
            if message.startswith(key + " ") or message.startswith(f"TRPOConfig.{key} "):
                raise UserError(f"{_flag(key)}: {message}") from None
        raise
