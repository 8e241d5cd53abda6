"""Gymnasium faces of the vectorized tasks: one episode at a time, starts set by ``reset``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from startcurriculum.envs.continuous_maze import MAX_SPEED, ContinuousMaze
from startcurriculum.envs.discrete_maze import DiscreteMaze
from startcurriculum.envs.layout import MazeLayout


class _MazeEnv(gym.Env):
    """What both maze faces share: starts set by ``reset``, the horizon, rendering."""

    metadata = {"render_modes": ["ansi"], "render_fps": 10}
    maze: DiscreteMaze | ContinuousMaze

    @property
    def start_space(self):
        return self.maze.start_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        start = (options or {}).get("start")
        if start is None:
            state = self.maze.start_space.sample_uniform(1, self.np_random)[0]
        else:
            state = self.maze.start_space.check_start(start)
        self._steps = 0
        obs = self.maze.reset(state[None])[0]
        return obs.copy(), {"success": False}

    def _advance(self, actions: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the one-episode batch; truncate at the horizon."""
        obs, reward, terminated = self.maze.step(actions)
        self._steps += 1
        done = bool(terminated[0])
        truncated = not done and self._steps >= self.maze.horizon
        return obs[0].copy(), float(reward[0]), done, truncated, {"success": done}

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        rows = self.maze.layout.to_ascii().splitlines()
        x, y = (int(v) for v in np.floor(self.maze.controllable[0] + 0.5))
        ny = len(rows)
        row = list(rows[ny - 1 - y])
        row[x] = "A"
        rows[ny - 1 - y] = "".join(row)
        return "\n".join(rows) + "\n"


class DiscreteMazeEnv(_MazeEnv):
    """The discrete maze as a Gymnasium environment.

    ``reset(options={"start": (x, y)})`` starts in that cell (a wall or off-grid start is an
    error); without a start, uniform over free cells. Episodes end on the goal (terminated) or
    after ``horizon`` steps (truncated). ``info["success"]`` tells whether the goal was reached.
    """

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 100,
        render_mode: str | None = None,
    ):
        self.maze = DiscreteMaze(layout=layout, horizon=horizon)
        nx, ny = self.maze.layout.shape
        # max(·, 1): a one-row or one-column maze still gets a non-degenerate bound.
        high = np.concatenate([[max(nx - 1, 1), max(ny - 1, 1)], np.ones(8)]).astype(np.float32)
        self.observation_space = gym.spaces.Box(
            low=np.zeros(10, dtype=np.float32), high=high, dtype=np.float32
        )
        self.action_space = gym.spaces.Discrete(4)
        self.render_mode = render_mode
        self._steps = 0

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(
                f"action must be one of 0 (up), 1 (right), 2 (down), 3 (left), got {action}"
            )
        return self._advance(np.array([action]))


class ContinuousMazeEnv(_MazeEnv):
    """The continuous maze as a Gymnasium environment (dynamics: :mod:`.continuous_maze`).

    Actions are Box(-1, 1, (2,)), scaled by 100 inside the environment; values outside the box
    are accepted and clipped there, as a Gaussian policy's raw output would be.
    Observation: (vx, vy, x, y, 8 neighbour bits), float32.
    ``reset(options={"start": (x, y)})`` starts at that position with velocity 0 (a wall or
    off-arena start is an error); without a start, uniform over the free space. Episodes end on
    the goal (terminated) or after ``horizon`` steps (truncated); ``info["success"]`` tells
    whether the goal was reached.
    """

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 100,
        asymmetric: bool = False,
        render_mode: str | None = None,
        asymmetry: float = 0.25,
    ):
        self.maze = ContinuousMaze(
            layout=layout, horizon=horizon, asymmetric=asymmetric, asymmetry=asymmetry
        )
        low_pos = self.maze.start_space.low
        high_pos = self.maze.start_space.high
        low = np.concatenate([[-MAX_SPEED, -MAX_SPEED], low_pos, np.zeros(8)])
        high = np.concatenate([[MAX_SPEED, MAX_SPEED], high_pos, np.ones(8)])
        self.observation_space = gym.spaces.Box(
            low=low.astype(np.float32), high=high.astype(np.float32), dtype=np.float32
        )
        self.action_space = gym.spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)
        self.render_mode = render_mode
        self._steps = 0

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,) or not np.isfinite(action).all():
            raise ValueError(f"action must be 2 finite numbers (ax, ay), got {action!r}")
        return self._advance(action[None])
