"""``config.json`` written by earlier versions, moved to today's layout (one place for all).

- before 0.2: maze options at the top level (now ``task_options``), a ``learner`` block (now
  ``trpo`` and ``parallel_episodes``);
- before the component registries: the selectors' and PM models' settings as flat keys
  (``tpg_temperature``, ``pmm_goal_value``, ...; now ``selector_options`` and
  ``performance_options``, the settings of the run's own selector and PM model only).

:func:`migrate` works on the dict alone, so that the report can read old runs too.
"""

from __future__ import annotations

from typing import Any

from startcurriculum.envs.registry import get_task, import_task_modules
from startcurriculum.errors import UserError

#: keys of configs written before task options and TRPOConfig had their own blocks
_LEGACY_TASK_KEYS = ("layout", "horizon", "asymmetric", "asymmetry")

#: flat keys of configs written before the registries → (component, block, field)
_FLAT_OPTIONS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "gs_low": (("gs", "selector_options", "low"),),
    "gs_high": (("gs", "selector_options", "high"),),
    "tpg_temperature": (("tpg", "selector_options", "temperature"),),
    "tpg_positive_only": (("tpg", "selector_options", "positive_only"),),
    "sg_half_one_sided": (("sg", "selector_options", "half_one_sided"),),
    "sg_delta": (("sg", "selector_options", "delta"),),
    "pmm_goal_value": (("pmm", "performance_options", "goal_value"),),
    "pmm_unvisited": (("pmm", "performance_options", "unvisited"),),
    "truth_rollouts": (
        ("truth", "performance_options", "rollouts"),
        ("visited", "performance_options", "rollouts"),
    ),
    "pmn_fit_iters": (("pmn", "performance_options", "fit_iters"),),
}


def migrate(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` (a config dict, changed in place) in today's layout."""
    _task_keys(data)
    if "learner" in data:
        learner = dict(data.pop("learner"))
        if "parallel_episodes" in learner:
            data.setdefault("parallel_episodes", learner.pop("parallel_episodes"))
        data["trpo"] = {**learner, **data.get("trpo", {})}
    _flat_options(data)
    return data


def _task_keys(data: dict[str, Any]) -> None:
    """Maze options into ``task_options`` (those the task has; the discrete maze never had an
    asymmetry)."""
    legacy = {key: data.pop(key) for key in _LEGACY_TASK_KEYS if key in data}
    if not legacy:
        return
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


def _flat_options(data: dict[str, Any]) -> None:
    """A flat key becomes a field of the block of the run's own component; the settings of
    components the run does not use are dropped (they never did anything)."""
    chosen = [data.get("curriculum", "sg"), data.get("performance", "pmm")]
    for key, targets in _FLAT_OPTIONS.items():
        if key not in data:
            continue
        value = data.pop(key)
        for component, block, name in targets:
            if component in chosen:
                options = dict(data.get(block) or {})
                options.setdefault(name, value)
                data[block] = options
