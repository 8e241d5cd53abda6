"""The README's "Your own environment" script runs as written, and its uniform-starts recipe
draws uniformly through the same wrapper."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _snippet() -> str:
    text = README.read_text(encoding="utf-8")
    start = text.index("```python\n", text.index("<!-- own-env -->")) + len("```python\n")
    return text[start : text.index("```\n", start)]


def test_the_readme_script_trains_a_curriculum_that_moves_its_starts(tmp_path):
    pytest.importorskip("stable_baselines3")
    script = tmp_path / "own_env.py"
    script.write_text(_snippet())
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    stats = ast.literal_eval(done.stdout.strip().splitlines()[-1])
    # the curriculum updated (J is refit only at updates) and draws from beyond the cells next
    # to the goal (half of its starts uniform over the room)
    assert stats["pm_coverage"] > 0 and stats["pm_mean"] > 0 and stats["start_support"] > 9


def test_uniform_starts_through_the_same_wrapper(tmp_path):
    pytest.importorskip("stable_baselines3")
    namespace: dict[str, object] = {}
    code = _snippet().split("torch.set_num_threads(1)")[0]  # the definitions, no training
    exec(compile(code, "README.md", "exec"), namespace)
    from startcurriculum import StartDistribution
    from startcurriculum.integrations import CurriculumWrapper

    space = namespace["space"]
    env = CurriculumWrapper(
        namespace["PointRoom"](),
        space,
        to_start=namespace["to_start"],
        distribution=StartDistribution("uniform"),
    )
    starts = np.array([env.reset(seed=k)[0] for k in range(400)], dtype=float)
    assert namespace["feasible"](starts).all()
    # both sides of the wall and the whole height, not the cells near the goal only
    assert (starts[:, 0] < 4).mean() > 0.25 and (starts[:, 0] > 6).mean() > 0.25
    assert starts[:, 1].max() > 8 and starts[:, 1].min() < 2
