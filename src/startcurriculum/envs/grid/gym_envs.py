"""Gymnasium faces of the mazes: :class:`~startcurriculum.envs.base.TaskEnv` plus a text
rendering. ``env.get_wrapper_attr("start_space")`` (or :func:`start_space_of`) reaches the
start space through Gymnasium's wrappers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from startcurriculum.envs.base import TaskEnv
from startcurriculum.envs.grid.continuous_maze import ContinuousMaze
from startcurriculum.envs.grid.discrete_maze import DiscreteMaze
from startcurriculum.envs.layout import MazeLayout


class _MazeEnv(TaskEnv):
    """What both maze faces share: the task protocol's face plus an ANSI rendering."""

    metadata = {"render_modes": ["ansi"], "render_fps": 10}
    task: DiscreteMaze | ContinuousMaze

    @property
    def maze(self) -> DiscreteMaze | ContinuousMaze:
        return self.task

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

    ``reset(options={"start": (x, y)})`` starts in that cell (a wall, hole or off-grid start is
    an error); without a start, uniform over free cells. Episodes end on the goal (terminated),
    in a hole (terminated, no success) or after ``horizon`` steps (truncated).
    ``info["is_success"]`` tells whether the goal was reached. Actions: 0 up, 1 right, 2 down,
    3 left; with ``slip`` p a move goes to either side instead with p / 2 each, drawn from the
    task's generator, which ``reset(seed=...)`` reseeds.
    """

    task: DiscreteMaze

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 100,
        slip: float = 0.0,
        render_mode: str | None = None,
    ):
        task = DiscreteMaze(layout=layout, horizon=horizon, slip=slip)
        super().__init__(task, render_mode=render_mode)


class ContinuousMazeEnv(_MazeEnv):
    """The continuous maze as a Gymnasium environment (dynamics: :mod:`.continuous_maze`).

    Actions are Box(-1, 1, (2,)), scaled by 100 inside the environment; values outside the box
    are accepted and clipped there, as a Gaussian policy's raw output would be.
    Observation: (vx, vy, x, y, 8 neighbour bits), float32.
    ``reset(options={"start": (x, y)})`` starts at that position with velocity 0 (a wall or
    off-arena start is an error); without a start, uniform over the free space. Episodes end on
    the goal (terminated) or after ``horizon`` steps (truncated); ``info["is_success"]`` tells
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
        task = ContinuousMaze(
            layout=layout, horizon=horizon, asymmetric=asymmetric, asymmetry=asymmetry
        )
        super().__init__(task, render_mode=render_mode)
