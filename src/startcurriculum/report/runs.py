"""Reading training run directories (``config.json`` + ``metrics.csv``), naming methods, and
grouping runs into the rows of a report.

A report row pools the seeds of one experiment, so runs are grouped by their whole
configuration: runs that share a method's name must agree in every setting but the seed, or
the report refuses rather than average different experiments into one row. Configs are
compared as nested dicts, key by key, with no list of known settings, so that the comparison
keeps working as the configuration's layout changes (keys moving into sub-dicts, renamed
sections).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import CONFIG as CONFIG_FILE
from startcurriculum.experiments.rundir import METRICS as METRICS_FILE
from startcurriculum.experiments.rundir import metrics_table

#: The columns the report needs; a metrics file without them cannot be summarised.
REQUIRED_COLUMNS = ("iteration", "env_steps", "extra_steps", "success_rate")
#: the one setting that is expected to differ between the runs of one report row
SEED_KEY = "seed"


class _Missing:
    """A config key that a run's config does not have (distinct from a null value)."""

    def __repr__(self) -> str:
        return "<missing>"


MISSING: Any = _Missing()


@dataclass
class Run:
    """One training run: its directory, its configuration and its evaluation rows by column."""

    path: Path
    config: dict
    metrics: dict[str, np.ndarray]

    @property
    def num_rows(self) -> int:
        """Number of complete evaluation rows."""
        column = self.metrics.get("iteration")
        return 0 if column is None else int(column.shape[0])

    @property
    def task(self) -> str:
        return str(self.config.get("task", "unknown"))

    @property
    def label(self) -> str:
        return method_label(self.config)


def method_label(config: dict) -> str:
    """The paper's name for a run's method, e.g. ``"UST"``, ``"SG"``, ``"SG PMM"``, ``"RC"``;
    a share ε of uniform starts adds `` +ε UST`` (``"SG PMM +0.5 UST"``; the adaptive share
    ``"SG PMM +adaptive UST"``), and runs under the asymmetric dynamics of Fig. 5b get
    `` (asym)``."""
    label = _base_label(config)
    share = _setting(config, "uniform_share")
    if isinstance(share, int | float) and share > 0:
        label += f" +{share:g} UST"
    elif share == "adaptive":
        label += " +adaptive UST"
    return label + " (asym)" if _setting(config, "asymmetric") is True else label


def _setting(config: dict, name: str) -> Any:
    """A setting the method's name depends on, wherever the config keeps it (top level or a
    sub-dict such as ``task_options``); None if absent or ambiguous."""
    try:
        value = config_value(config, name)
    except UserError:
        return None
    return None if value is MISSING else value


def _base_label(config: dict) -> str:
    """The method's name from its components' registered labels: the selector's (or the
    baseline's, which has no PM model), the PM model's, then what their non-default settings
    add (e.g. ``"TPG PMM (η=1)"``). A component that is not registered (its module not
    imported) is named by its name in capitals."""
    from startcurriculum.baselines.base import BASELINES
    from startcurriculum.experiments.migrations import migrate
    from startcurriculum.performance import PERFORMANCE_MODELS
    from startcurriculum.selection import SELECTORS

    curriculum = _setting(config, "curriculum")
    if curriculum is None:
        raise UserError("run config has no 'curriculum' key")
    with contextlib.suppress(UserError):  # a config that did not normalize: flat keys
        config = migrate(dict(config))
    curriculum = str(curriculum).strip().lower()
    if curriculum in BASELINES:
        return _parts(BASELINES, curriculum, config.get("baseline_options"))[0]
    name, selector_variant = _parts(SELECTORS, curriculum, config.get("selector_options"))
    if curriculum in SELECTORS and "ignores-performance" in SELECTORS.get(curriculum).tags:
        return name
    performance = _setting(config, "performance")
    if performance is None:
        return name
    performance = str(performance).strip().lower()
    label, variant = _parts(PERFORMANCE_MODELS, performance, config.get("performance_options"))
    if performance not in PERFORMANCE_MODELS:
        label = " " + label
    return name + label + variant + selector_variant


def _parts(registry: Any, name: str, options: Any) -> tuple[str, str]:
    if name not in registry:
        return name.upper(), ""
    try:
        return registry.get(name).name_parts(options if isinstance(options, dict) else {})
    except UserError:
        return registry.get(name).name_parts({})


def load_run(path: Path | str) -> Run:
    """Read ``config.json`` and ``metrics.csv`` of the run directory ``path``."""
    path = Path(path)
    config_path = path / CONFIG_FILE
    try:
        config = json.loads(config_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"{path} is not a run directory: no {CONFIG_FILE}") from None
    except json.JSONDecodeError as error:
        raise UserError(f"{config_path} is not valid JSON: {error}") from None
    if not isinstance(config, dict):
        raise UserError(f"{config_path} must hold a JSON object")
    config = _normalized(config)
    metrics = read_metrics(path / METRICS_FILE)
    return Run(path=path, config=config, metrics=metrics)


def _normalized(config: dict[str, Any]) -> dict[str, Any]:
    """The config in today's layout with every default filled in, so that runs written by
    earlier versions (maze options at the top level, a ``learner`` block) compare equal to
    new ones; a config that does not parse (e.g. a task from a module not imported) as is."""
    from startcurriculum.experiments.config import TrainConfig

    try:
        return TrainConfig.from_dict(config).validate().to_dict()
    except (UserError, TypeError):
        return config


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """Parse a metrics CSV into one array per column.

    The trainer appends a row per evaluation, so a crash can leave the last line cut short:
    rows are those of :func:`~startcurriculum.experiments.rundir.metrics_table` (a last line
    without its newline is dropped), as for a resume. An empty field reads as NaN. If a
    resumed run repeated iterations, the last row of each wins.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"no {METRICS_FILE} in {path.parent}") from None
    header, body = metrics_table(text)
    if not header:
        return {}
    missing = [name for name in REQUIRED_COLUMNS if name not in header]
    if missing:
        raise UserError(f"{path} lacks column(s) {', '.join(missing)}")
    for number, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise UserError(
                f"{path}: row {number} has {len(row)} fields, the header has {len(header)}"
            )
    columns = {name: _column([row[k] for row in body]) for k, name in enumerate(header)}
    for name in REQUIRED_COLUMNS:
        if columns[name].dtype.kind not in "iuf":
            raise UserError(f"{path}: column {name} is not numeric")
    if not np.all(np.isfinite(columns["iteration"])):
        raise UserError(f"{path}: column iteration has empty or non-finite values")
    return _last_row_per_iteration(columns)


def _column(values: list[str]) -> np.ndarray:
    stripped = [value.strip() for value in values]
    try:
        return np.array([int(value) for value in stripped], dtype=np.int64)
    except (ValueError, OverflowError):
        pass
    try:
        return np.array([float(value) if value else np.nan for value in stripped])
    except ValueError:
        return np.array(stripped, dtype=str)


def _last_row_per_iteration(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    iterations = columns["iteration"]
    if iterations.dtype.kind == "f" and np.all(iterations == np.round(iterations)):
        iterations = iterations.astype(np.int64)
        columns["iteration"] = iterations
    if iterations.size < 2 or np.all(np.diff(iterations) > 0):
        return columns
    # np.unique keeps the first occurrence, so look at the rows in reverse order.
    _, first_in_reversed = np.unique(iterations[::-1], return_index=True)
    keep = iterations.size - 1 - first_in_reversed
    return {name: values[keep] for name, values in columns.items()}


def find_runs(root: Path | str) -> list[Run]:
    """Every run directory under ``root`` (``root`` included) with at least one complete row."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(f"{root} is not a directory")
    runs = []
    for directory, subdirectories, files in os.walk(root):
        subdirectories.sort()
        if CONFIG_FILE in files and METRICS_FILE in files:
            run = load_run(Path(directory))
            if run.num_rows > 0:
                runs.append(run)
    return sorted(runs, key=lambda run: run.path)


def leaf_keys(config: dict, prefix: str = "") -> list[str]:
    """Every setting of a nested config as a dotted key, e.g. ``learner.batch_size``."""
    keys: list[str] = []
    for key, value in config.items():
        if isinstance(value, dict) and value:
            keys += leaf_keys(value, f"{prefix}{key}.")
        else:
            keys.append(f"{prefix}{key}")
    return keys


def config_value(config: dict, key: str) -> Any:
    """The value of a dotted key (``task_options.layout``), or :data:`MISSING`.

    A key without a dot that is not at the top level names the one setting of that name in a
    sub-dict, so ``layout`` finds ``task_options.layout`` too; a name found in several
    sub-dicts is ambiguous and refused.
    """
    value: Any = config
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            value = MISSING
            break
        value = value[part]
    if value is not MISSING or "." in key:
        return value
    matches = [path for path in leaf_keys(config) if path.rsplit(".", 1)[-1] == key]
    if len(matches) > 1:
        raise UserError(f"config key {key!r} is ambiguous; name one of: {', '.join(matches)}")
    return config_value(config, matches[0]) if matches else MISSING


def differing_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested config dicts (a key present in
    one only counts as differing)."""
    out: list[str] = []
    for key in sorted(set(a) | set(b), key=str):
        va, vb = a.get(key, MISSING), b.get(key, MISSING)
        if isinstance(va, dict) and isinstance(vb, dict):
            out += differing_keys(va, vb, prefix=f"{prefix}{key}.")
        elif va is not vb and va != vb:
            out.append(f"{prefix}{key}")
    return out


def format_value(value: Any) -> str:
    """A config value as it reads in a label: ``0.25``, ``true``, ``paper_maze.txt``."""
    if value is MISSING:
        return "–"
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str) and ("/" in value or os.sep in value):
        return Path(value).name or value  # a layout file reads by its name
    return str(value)


_PLACEHOLDER = re.compile(r"\{([^{}]*)\}")


def render_label(template: str, method: str, task: str, config: dict) -> str:
    """A group's name from ``template``: ``{method}``, ``{task}`` and ``{KEY}`` for any config
    key (dotted or a unique name, as for :func:`config_value`) are replaced by their values."""

    def value(match: re.Match[str]) -> str:
        key = match.group(1).strip()
        if key == "method":
            return method
        if key == "task":
            return task
        if key == SEED_KEY:
            raise UserError("--label cannot use {seed}: the seeds of a group are pooled")
        found = config_value(config, key)
        if found is MISSING:
            raise UserError(
                f"--label names {{{key}}}, which the runs' config does not have; use "
                "{method}, {task} or a config key such as {" + leaf_keys(config)[0] + "}"
            )
        return format_value(found)

    return _PLACEHOLDER.sub(value, template)


def _comparable(config: dict, ignore: Sequence[str]) -> dict:
    """The config without the seed and the ``ignore`` keys (resolved as config_value does)."""
    data = json.loads(json.dumps(config))  # a deep copy
    data.pop(SEED_KEY, None)
    for key in ignore:
        path = key if "." in key or key in config else _resolve(config, key)
        parts = path.split(".")
        parent: Any = data
        for part in parts[:-1]:
            parent = parent.get(part, {}) if isinstance(parent, dict) else {}
        if isinstance(parent, dict):
            parent.pop(parts[-1], None)
    return data


def _resolve(config: dict, key: str) -> str:
    matches = [path for path in leaf_keys(config) if path.rsplit(".", 1)[-1] == key]
    return matches[0] if len(matches) == 1 else key


def group_runs(
    runs: Iterable[Run],
    group_by: Sequence[str] = (),
    label: str | None = None,
    skip_missing: bool = False,
) -> dict[tuple[str, str], list[Run]]:
    """Runs keyed by ``(task, name)``: per task, UST first, then by name.

    A group is a task, a method (:func:`method_label`) and the values of the ``group_by`` keys;
    its runs must agree in every other setting but the seed, or this raises a
    :class:`UserError` naming the keys in which they differ. A group is named by ``label``
    (see :func:`render_label`), by default the method plus ``(key=value, …)`` for each
    ``group_by`` key whose value is not what a run of that task and method gets by default
    (a factor study's baseline keeps the method's plain name, each variant shows what it
    changed, whichever of them a report holds; see :func:`_group_name`). A ``group_by`` key
    that no run has is refused, or left out with ``skip_missing`` (a preset's keys, some of
    which only some of its methods have).
    """
    runs = list(runs)
    group_by = [key.strip() for key in group_by if key.strip()]
    kept = []
    for key in group_by:
        if key == SEED_KEY:
            raise UserError("cannot --group-by seed: a report row pools the seeds of a method")
        if all(config_value(run.config, key) is MISSING for run in runs):
            if skip_missing:
                continue
            known = sorted({k for run in runs for k in leaf_keys(run.config)} - {SEED_KEY})
            raise UserError(f"no run's config has key {key!r}; valid keys are: {', '.join(known)}")
        kept.append(key)
    group_by = kept
    groups: dict[tuple[str, str, tuple[str, ...]], list[Run]] = {}
    for run in runs:
        values = tuple(format_value(config_value(run.config, key)) for key in group_by)
        groups.setdefault((run.task, run.label, values), []).append(run)
    for (task, method, _), members in groups.items():
        _check_agreement(task, method, members, group_by)
    named: dict[tuple[str, str], list[Run]] = {}
    origin: dict[tuple[str, str], tuple[str, ...]] = {}
    for (task, method, values), members in groups.items():
        if label is not None:
            name = render_label(label, method, task, members[0].config)
        else:
            siblings = [v for (t, m, v) in groups if (t, m) == (task, method)]
            name = _group_name(method, group_by, values, siblings, members[0].config)
        if (task, name) in named:
            other = origin[task, name]
            raise UserError(
                f"two groups of runs on {task} would both be named {name!r} "
                f"({named[task, name][0].path} and {members[0].path}"
                + (
                    f", {', '.join(group_by)} = {', '.join(other)} and {', '.join(values)}"
                    if group_by
                    else ""
                )
                + "); put a key they differ in into --label"
            )
        named[task, name] = members
        origin[task, name] = values
    order = sorted(named, key=lambda key: (key[0], key[1] != "UST", key[1]))
    return {key: named[key] for key in order}


#: settings that change no trained number: runs that differ only in them are one group
UNTRAINED_KEYS = ("map_every",)


def split_by_settings(
    label: str, members: Sequence[Run], keys: Sequence[str] | None = None
) -> dict[str, list[Run]]:
    """Runs of one method (``label``) split by the values of ``keys`` (by default every setting
    but the seed and :data:`UNTRAINED_KEYS` in which they differ), each part named by
    :func:`_group_name`: ``label (key=value, …)`` for the keys whose value is not the
    default, the plain ``label`` for the part with every default. Two parts that would read
    the same are refused."""
    members = list(members)
    if keys is None:
        keys = differing_settings(members)
    if not keys:
        return {label: members}
    parts: dict[str, list[Run]] = {}
    for run in members:
        raw = json.dumps([config_value(run.config, key) for key in keys], default=str)
        parts.setdefault(raw, []).append(run)
    shown = [
        tuple(format_value(config_value(runs[0].config, key)) for key in keys)
        for runs in parts.values()
    ]
    named: dict[str, list[Run]] = {}
    for values, runs in zip(shown, parts.values(), strict=True):
        name = _group_name(label, keys, values, shown, runs[0].config)
        if name in named:
            raise UserError(
                f"runs of {label} in {named[name][0].path} and {runs[0].path} differ in "
                f"{', '.join(keys)} but would both be named {name!r}"
            )
        named[name] = runs
    return named


def differing_settings(members: Sequence[Run], ignore: Sequence[str] = ()) -> list[str]:
    """The dotted keys in which the configs of ``members`` differ, but the seed,
    :data:`UNTRAINED_KEYS` and ``ignore``, in first-seen order."""
    if not members:
        return []
    left_out = {SEED_KEY, *UNTRAINED_KEYS, *ignore}
    reference = _comparable(members[0].config, ())
    keys: list[str] = []
    for run in members[1:]:
        for key in differing_keys(reference, _comparable(run.config, ())):
            if key not in keys and key not in left_out:
                keys.append(key)
    return keys


_DEFAULTS: dict[tuple[str, str, str], dict[str, Any] | None] = {}


def _default_config(config: dict) -> dict[str, Any] | None:
    """The config a run of ``config``'s task, curriculum and PM model gets with nothing else
    set (the task's own defaults included), or None where it does not build."""
    from startcurriculum.experiments.config import TrainConfig

    names = ("task", "curriculum", "performance")
    key = (str(config.get("task")), str(config.get("curriculum")), str(config.get("performance")))
    if key not in _DEFAULTS:
        base = {name: config[name] for name in names if name in config}
        try:
            _DEFAULTS[key] = TrainConfig.from_dict(base).validate().to_dict()
        except (UserError, TypeError, ValueError):
            _DEFAULTS[key] = None
    return _DEFAULTS[key]


def _group_name(
    method: str,
    keys: Sequence[str],
    values: tuple[str, ...],
    siblings: Sequence[tuple[str, ...]],
    config: dict,
) -> str:
    """``method (key=value, …)`` for the keys whose value is not the default a run of the
    config's task and method gets; where that default is unknown (a task or component not
    registered), for the keys whose value differs between the method's groups (``siblings``,
    its own values included). A key the method's own name already states (``"SG PMM
    (unvisited keep)"`` for ``unvisited=keep``) is not repeated. The name depends on the run
    alone, not on which other groups a report holds."""
    defaults = _default_config(config)
    shown = []
    for k, (key, value) in enumerate(zip(keys, values, strict=True)):
        if defaults is not None:
            apart = value != format_value(config_value(defaults, key))
        else:
            apart = len({sibling[k] for sibling in siblings}) > 1
        leaf = key.rsplit(".", 1)[-1]
        if apart and f"{leaf} {value}" not in method and f"{leaf}={value}" not in method:
            shown.append(f"{leaf}={value}")
    return method + (f" ({', '.join(shown)})" if shown else "")


def _check_agreement(task: str, method: str, members: list[Run], group_by: Sequence[str]) -> None:
    """Refuse to pool runs of one method that differ in more than the seed."""
    reference = _comparable(members[0].config, group_by)
    differing: dict[str, Run] = {}
    for run in members[1:]:
        for key in differing_keys(reference, _comparable(run.config, group_by)):
            differing.setdefault(key, run)
    if not differing:
        return
    keys = list(differing)
    shown = ", ".join(keys[:5]) + (f" and {len(keys) - 5} more" if len(keys) > 5 else "")
    raise UserError(
        f"runs of {method} on {task} differ in more than the seed: in {shown} "
        f"(e.g. {members[0].path} and {differing[keys[0]].path}); report them as separate "
        f"groups with --group-by {keys[0]} (and name them with --label), or report fewer "
        "directories"
    )
