"""Reading training run directories (``config.json`` + ``metrics.csv``) and naming methods."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from startcurriculum.errors import UserError
from startcurriculum.experiments.rundir import CONFIG as CONFIG_FILE
from startcurriculum.experiments.rundir import METRICS as METRICS_FILE

#: The columns the report needs; a metrics file without them cannot be summarised.
REQUIRED_COLUMNS = ("iteration", "env_steps", "extra_steps", "success_rate")
#: Start-state baselines from other papers: they have no performance-measure variant.
BASELINES = frozenset({"rc", "asp", "asp-rc", "sagg-riac"})
_PERFORMANCE_SUFFIX = {"truth": "", "pmm": " PMM", "visited": " VISITED", "pmn": " PMN"}
_PERFORMANCE_SUFFIX["critic"] = " PMN"  # the paper's PMN is the TRPO critic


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
    runs under the asymmetric dynamics of Fig. 5b get `` (asym)``."""
    label = _base_label(config)
    return label + " (asym)" if config.get("asymmetric") else label


def _base_label(config: dict) -> str:
    """The method's name from its curriculum and performance model."""
    try:
        curriculum = str(config["curriculum"]).strip().lower()
    except KeyError:
        raise UserError("run config has no 'curriculum' key") from None
    if curriculum == "ust":
        return "UST"
    name = curriculum.upper()
    if curriculum in BASELINES:
        return name
    performance = config.get("performance")
    if performance is None:
        return name
    performance = str(performance).strip().lower()
    suffix = _PERFORMANCE_SUFFIX.get(performance, " " + performance.upper())
    if performance == "pmm" and config.get("pmm_goal_value") is not None:
        suffix += f" (goal={config['pmm_goal_value']:g})"
    if curriculum == "tpg" and config.get("tpg_positive_only") is False:
        suffix += " (all gains)"
    return name + suffix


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
    metrics = read_metrics(path / METRICS_FILE)
    return Run(path=path, config=config, metrics=metrics)


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """Parse a metrics CSV into one array per column.

    The trainer appends a row per evaluation, so a crash can leave the last line cut short: a
    last line with too few fields (or cut right after a comma) is dropped. An empty field
    elsewhere reads as NaN. If a resumed run repeated iterations, the last row of each wins.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"no {METRICS_FILE} in {path.parent}") from None
    rows = list(csv.reader(io.StringIO(text)))
    rows = [row for row in rows if row]  # blank lines carry nothing
    if not rows:
        return {}
    header = [name.strip() for name in rows[0]]
    missing = [name for name in REQUIRED_COLUMNS if name not in header]
    if missing:
        raise UserError(f"{path} lacks column(s) {', '.join(missing)}")
    body = rows[1:]
    if body and _is_partial(body[-1], len(header), text):
        body = body[:-1]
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


def _is_partial(row: list[str], width: int, text: str) -> bool:
    if len(row) != width:
        return True
    # A line cut right after a separator still has every field, the last one empty.
    return not text.endswith(("\n", "\r")) and row[-1].strip() == ""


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


def group_runs(runs: Iterable[Run]) -> dict[tuple[str, str], list[Run]]:
    """Runs keyed by ``(task, method label)``: per task, UST first, then by label."""
    groups: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        groups.setdefault((run.task, run.label), []).append(run)
    order = sorted(groups, key=lambda key: (key[0], key[1] != "UST", key[1]))
    return {key: groups[key] for key in order}
