"""One registry per kind of component: an unknown name is one clear line, and a selector and
a PM model added in one file (docs/extending.md's ``my_components.py``, run as written there)
through ``--import`` are usable from ``train``, the library, ``config.json`` and the report's
labels with nothing else edited."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from startcurriculum.baselines import BASELINES
from startcurriculum.errors import UserError
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.performance import PERFORMANCE_MODELS
from startcurriculum.report.runs import method_label
from startcurriculum.selection import SELECTORS, SelectionContext

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


@pytest.fixture(scope="module")
def components_dir(tmp_path_factory):
    """docs/extending.md's my_components.py, written out as a module and imported."""
    text = DOC.read_text()
    start = text.index("```python\n", text.index("<!-- my_components.py -->")) + len("```python\n")
    folder = tmp_path_factory.mktemp("components")
    (folder / "my_components.py").write_text(text[start : text.index("```\n", start)])
    sys.path.insert(0, str(folder))
    import my_components  # noqa: F401  (registers topk and smoothed)

    yield folder
    sys.path.remove(str(folder))


def test_unknown_names_are_one_line_listing_the_valid_ones():
    with pytest.raises(UserError, match=r"^unknown curriculum 'nope'; valid are: ust, gs, spcrl"):
        TrainConfig(curriculum="nope").validate()
    with pytest.raises(UserError, match=r"^unknown performance model 'nope'; valid are: pmm"):
        TrainConfig(performance="nope").validate()
    with pytest.raises(UserError, match=r"^unknown baseline 'sg'; valid are: rc, "):
        BASELINES.get("sg")
    assert set(BASELINES) == {
        "rc", "asp", "asp-rc", "sagg-riac", "alp-gmm", "demo-reverse", "plr", "vds"
    }  # fmt: skip


def test_settings_blocks_are_checked_and_filled():
    config = TrainConfig(curriculum="tpg", selector_options={"temperature": 1.0}).validate()
    assert config.selector_options == {"temperature": 1.0, "positive_only": True}
    assert config.performance_options == {"goal_value": None, "unvisited": "zero"}
    assert config.baseline_options == {}
    with pytest.raises(UserError, match=r"^selector 'tpg' has no option delta; its options are"):
        TrainConfig(curriculum="tpg", selector_options={"delta": 1.0}).validate()
    with pytest.raises(UserError, match="selector_options do not apply to curriculum 'rc'"):
        TrainConfig(curriculum="rc", selector_options={"delta": 1.0}).validate()
    rc = TrainConfig(task="maze-point", curriculum="rc").validate()
    assert rc.baseline_options["n_new"] == 200  # the task's constant, now in config.json


def test_an_old_config_with_flat_settings_loads_into_the_blocks():
    old = {"curriculum": "tpg", "performance": "pmm", "tpg_temperature": 1.0}
    old |= {"tpg_positive_only": False}
    old |= {"sg_delta": 0.5, "pmm_goal_value": 1.0, "truth_rollouts": 3, "gs_low": 0.2}
    config = TrainConfig.from_dict(old).validate()
    assert config.selector_options == {"temperature": 1.0, "positive_only": False}
    assert config.performance_options["goal_value"] == 1.0
    assert (
        method_label(old) == method_label(config.to_dict()) == "TPG PMM (goal=1) (all gains) (η=1)"
    )


def test_a_component_from_another_module_through_the_library(components_dir):
    config = TrainConfig(
        curriculum="topk",
        performance="smoothed",
        selector_options={"k": 2},
        imports=["my_components"],
    ).validate()
    assert config.performance_options == {"a": 1.0, "b": 1.0}
    assert method_label(config.to_dict()) == "TOPK SMOOTHED (k=2)"
    selector = SELECTORS.build("topk", {"k": 2})
    free = np.array([[True, True], [False, True]])
    values = np.array([[0.5, 0.9], [0.0, 0.7]])
    context = SelectionContext(values, np.zeros((2, 2)), free, iteration=0, total_iterations=1)
    np.testing.assert_array_equal(selector.probabilities(context), [[0, 0.5], [0, 0.5]])
    assert "smoothed" in PERFORMANCE_MODELS


def test_a_component_from_another_module_through_train(tmp_path, components_dir):
    out = tmp_path / "run"
    path = os.pathsep.join([str(components_dir), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    result = subprocess.run(
        [
            sys.executable, "-m", "startcurriculum.cli", "--import", "my_components", "train",
            "--curriculum", "topk", "--topk-k", "4", "--performance", "smoothed",
            "--smoothed-a", "0.5", "--iterations", "10", "--batch-size", "300",
            "--out", str(out), "--no-progress",
        ],
        capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["selector_options"] == {"k": 4}
    assert config["performance_options"] == {"a": 0.5, "b": 1.0}
    assert (out / "metrics.csv").read_text().count("\n") == 3  # header and 2 rows
    shown = subprocess.run(
        [sys.executable, "-m", "startcurriculum.cli", "--import", "my_components", "train",
         "--help"],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert "--topk-k" in shown.stdout and "--smoothed-b" in shown.stdout


def test_the_extending_guides_task_trains_and_reruns_as_written(tmp_path):
    pytest.importorskip("torch")
    text = DOC.read_text()
    start = text.index("```python\n", text.index("<!-- my_tasks.py -->")) + len("```python\n")
    (tmp_path / "my_tasks.py").write_text(text[start : text.index("```\n", start)])
    # the guide's two commands, with fewer iterations
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))

    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "startcurriculum.cli", *args, "--no-progress"]
        return subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)

    ran = cli(
        "--import", "my_tasks", "train", "--task", "corridor", "--length", "20",
        "--iterations", "10", "--batch-size", "300", "--out", "runs/c",
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    config = json.loads((tmp_path / "runs/c/config.json").read_text())
    assert config["imports"] == ["my_tasks"] and config["task_options"]["length"] == 20
    again = cli("train", "--from", "runs/c/config.json", "--out", "runs/c-again")
    assert again.returncode == 0, again.stderr

    def rows(run: str) -> list[dict[str, str]]:
        lines = (tmp_path / run / "metrics.csv").read_text().splitlines()
        header = lines[0].split(",")
        return [
            {k: v for k, v in zip(header, line.split(","), strict=True) if "time" not in k}
            for line in lines[1:]
        ]

    assert len(rows("runs/c")) == 2 and rows("runs/c") == rows("runs/c-again")
