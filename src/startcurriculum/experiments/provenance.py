"""Which code trained a run: one record per start or resume, kept in the run's ``code.json``.

A run's numbers depend on the exact code (TRPO is chaotic: a change of float rounding gives
another trajectory from the same seed), and a resumed run may have been continued by a newer
version. Each invocation of :func:`~startcurriculum.experiments.train.train` therefore appends
the package version, the git commit of the package's source (with whether it had uncommitted
changes), and the versions of Python, numpy and torch, together with the iteration it started
from.
"""

from __future__ import annotations

import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

import startcurriculum

#: seconds allowed for each git query; a slow or missing git leaves the commit unknown
_GIT_TIMEOUT = 5.0


def _git(source: Path, *args: str) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(
            ["git", "-C", str(source), *args],
            capture_output=True,
            text=True,
            timeout=_GIT_TIMEOUT,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None


def source_commit(source: Path | None = None) -> tuple[str | None, bool | None]:
    """The git commit holding ``source`` (the package directory by default) and whether the
    files under it differ from that commit; ``(None, None)`` outside a git checkout (an
    installed wheel) or without git."""
    source = Path(startcurriculum.__file__).parent if source is None else Path(source)
    head = _git(source, "rev-parse", "HEAD")
    if head is None or head.returncode != 0:
        return None, None
    diff = _git(source, "diff", "--quiet", "HEAD", "--", ".")
    dirty = None if diff is None or diff.returncode not in (0, 1) else diff.returncode == 1
    return head.stdout.strip(), dirty


def code_record(iteration: int) -> dict[str, Any]:
    """What is running now, for a run (re)started at ``iteration``."""
    import torch

    commit, dirty = source_commit()
    return {
        "started_at_iteration": int(iteration),
        "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "startcurriculum": startcurriculum.__version__,
        "commit": commit,
        "dirty": dirty,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
    }
