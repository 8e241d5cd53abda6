"""A task that is not a maze, in one file: a 1-D chain with a pit, registered as "chain".

Cells 0 .. length-1; the agent moves left or right (action 0 / 1). Reaching the last cell is a
success; stepping into cell 0, the pit, ends the episode as a failure; otherwise the episode is
truncated at the horizon, and the learner bootstraps there (``horizon_is_terminal`` False).
Starts: any cell but the pit; the first starts are the cell next to the goal.

Imported by the tests (and by ``startcurriculum --import chain_task`` with this directory on
``PYTHONPATH``); nothing else in the package knows about it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from startcurriculum.envs import StepResult, register_task
from startcurriculum.spaces import FiniteStartSet, GridStartSpace


class Chain:
    horizon_is_terminal = False
    walk_resets_state = False
    action_space = gym.spaces.Discrete(2)

    def __init__(
        self, length: int = 10, horizon: int = 30, finite: bool = False, evaluation_size: int = 0
    ):
        self.length, self.horizon = int(length), int(horizon)
        free = np.ones(self.length, dtype=bool)
        free[0] = False  # the pit is no start
        if finite:  # the same starts as a finite set: no cells, network PM models only
            cells = np.arange(1, self.length, dtype=float)[:, None]
            self.start_space = FiniteStartSet(
                states=cells,
                initial=[self.length - 3],
                low=[0.0],
                high=[self.length - 1.0],
                feasible=lambda s: s[:, 0] >= 1.0,
                evaluation_size=evaluation_size or self.length - 1,
            )
        else:
            self.start_space = GridStartSpace(
                free=free, goal=(self.length - 1,), initial_cells=[[self.length - 2]]
            )
        self.observation_space = gym.spaces.Box(0.0, 1.0, (2,), np.float32)
        self.x = np.zeros(0, dtype=np.int64)

    def _obs(self, x: np.ndarray) -> np.ndarray:
        return np.stack([x / (self.length - 1), np.ones_like(x)], axis=1).astype(np.float32)

    @property
    def controllable(self) -> np.ndarray:
        return self.x[:, None].astype(np.float64)

    def _cells(self, starts: np.ndarray) -> np.ndarray:
        starts = np.asarray(starts, dtype=float).reshape(-1, 1)
        for row in starts[~self.start_space.is_feasible(starts)][:1]:
            self.start_space.check_start(row)
        return np.round(starts[:, 0]).astype(np.int64)

    def reset(self, starts: np.ndarray) -> np.ndarray:
        self.x = self._cells(starts)
        return self._obs(self.x)

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        self.x[index] = self._cells(starts)
        return self._obs(self.x[index])

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        return np.round(np.asarray(obs, dtype=np.float64)[:, :1] * (self.length - 1))

    def step(self, actions: np.ndarray) -> StepResult:
        before = self.x
        self.x = np.clip(before + 2 * np.asarray(actions, dtype=np.int64) - 1, 0, self.length - 1)
        success = (self.x == self.length - 1) & (before != self.length - 1)
        terminated = success | (self.x == 0)
        return StepResult(self._obs(self.x), success.astype(np.float32), terminated, success)


@dataclass
class ChainSettings:
    length: int = field(default=10, metadata={"help": "cells of the chain, the pit included"})
    horizon: int = field(default=30, metadata={"help": "episode length T"})
    finite: bool = field(default=False, metadata={"help": "starts as a finite set (no cells)"})
    evaluation_size: int = field(
        default=0, metadata={"help": "finite set: states evaluated (0: every one)"}
    )

    def __post_init__(self) -> None:
        if self.length < 3:
            raise ValueError(f"a chain needs at least 3 cells, got {self.length}")


@register_task("chain", ChainSettings, "a 1-D chain: goal at the right end, a pit at the left")
def make_chain(settings: ChainSettings) -> Chain:
    return Chain(settings.length, settings.horizon, settings.finite, settings.evaluation_size)


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``python -m startcurriculum.cli ARGS`` with this directory on ``PYTHONPATH``, so that
    ``--import chain_task`` (or a run whose config imports it) finds the chain."""
    here = str(Path(__file__).parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([here, os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, "-m", "startcurriculum.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
