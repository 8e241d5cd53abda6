"""The core stays light: ``import startcurriculum`` loads numpy and gymnasium, never torch."""

from __future__ import annotations

import subprocess
import sys


def test_core_import_does_not_load_torch_or_matplotlib():
    code = (
        "import sys, startcurriculum, startcurriculum.curriculum, startcurriculum.performance, "
        "startcurriculum.selection, startcurriculum.spaces, startcurriculum.report; "
        "print(sorted(m for m in ('torch', 'matplotlib') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_gymnasium_id_is_registered_on_import():
    import gymnasium as gym

    import startcurriculum  # noqa: F401

    assert "startcurriculum/DiscreteMaze-v0" in gym.registry
