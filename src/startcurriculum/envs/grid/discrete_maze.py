"""The discrete maze of the paper's §5.1, vectorized: many episodes stepped at once.

State: the agent's cell. Actions: 0 up (y+1), 1 right (x+1), 2 down (y-1), 3 left (x-1); a
move into a wall or off the grid leaves the agent in place. Reward 1 when a step moves the agent
into the goal cell, which ends the episode (``success_rule="enter"``, the paper's; with ``"stay"`` a
step that leaves an agent standing on the goal — a bump into a wall from a start on it — counts
too). Observation (10-D): x, y, then 8 bits, 1 where the
neighbouring cell is a wall or outside the grid, in the order (x-1,y+1) (x,y+1) (x+1,y+1)
(x-1,y) (x+1,y) (x-1,y-1) (x,y-1) (x+1,y-1). Everything is a table look-up on flat cell
indices, so a step of any number of episodes is three numpy indexing operations.

Beyond the paper, FrozenLake's two features (Gymnasium's ``FrozenLake-v1``):

- **holes**: a layout's ``H`` cells. A move into a hole is allowed and ends the episode as a
  failure (terminated, reward 0, no success). Holes are neither walls (the observation's bits
  do not show them: the agent learns where they are) nor starts (the start space's free cells
  leave them out, so evaluation and curricula never start there).
- **slip** ``p``: a move goes the intended way with probability 1 − p and to either side of it
  (the two perpendicular moves) with p / 2 each; FrozenLake's slippery ice is p = 2/3. The
  draws come from the task's own generator (``seed``); with p = 0 (the default) none is drawn
  and the maze is the paper's, deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from startcurriculum.envs.base import StepResult
from startcurriculum.envs.layout import MazeLayout, resolve_layout
from startcurriculum.envs.registry import register_task
from startcurriculum.errors import UserError
from startcurriculum.spaces import GridStartSpace

# (dx, dy) per action: up, right, down, left.
#: "enter": a step must move the agent into the goal (the paper's rule); "stay": ending a step
#: on the goal is enough, so a start on the goal next to a wall succeeds by bumping into it.
SUCCESS_RULES = ("enter", "stay")
ACTION_MOVES = np.array([(0, 1), (1, 0), (0, -1), (-1, 0)], dtype=np.int64)
# Neighbour offsets of the 8 observation bits, in the order of docs/paper-settings.md §1.
NEIGHBOUR_OFFSETS = np.array(
    [(-1, 1), (0, 1), (1, 1), (-1, 0), (1, 0), (-1, -1), (0, -1), (1, -1)], dtype=np.int64
)


def neighbour_bits(free: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """(N, 8) float32: 1 where the neighbour of each (x, y) in ``coords`` is blocked."""
    nbr = coords[:, None, :] + NEIGHBOUR_OFFSETS[None, :, :]
    nx, ny = free.shape
    inside = (nbr[..., 0] >= 0) & (nbr[..., 0] < nx) & (nbr[..., 1] >= 0) & (nbr[..., 1] < ny)
    blocked = ~inside
    blocked[inside] = ~free[nbr[inside][:, 0], nbr[inside][:, 1]]
    return blocked.astype(np.float32)


class DiscreteMaze:
    """A batch of discrete-maze episodes, a :class:`~startcurriculum.envs.base.VectorTask`.

    ``reset(starts)`` begins len(starts) episodes. Every termination is a success (the goal),
    and the horizon is part of the task (``horizon_is_terminal``, docs/paper-settings.md §9).
    """

    observation_dim = 10
    n_actions = 4
    discrete_actions = True
    horizon_is_terminal = True
    walk_resets_state = True

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 100,
        success_rule: str = "enter",
        slip: float = 0.0,
        seed: int = 0,
    ):
        if horizon <= 0:
            raise UserError(f"horizon must be a positive number of steps, got {horizon}")
        if success_rule not in SUCCESS_RULES:
            raise UserError(
                f"unknown success rule {success_rule!r}; valid are {', '.join(SUCCESS_RULES)}"
            )
        self.slip = check_slip(slip)
        self.rng = np.random.default_rng(seed)
        self.success_rule = success_rule
        self.layout = resolve_layout(layout)
        self.horizon = int(horizon)
        self.start_space = GridStartSpace(free=self.layout.free, goal=self.layout.goal)
        holes = self.layout.holes
        self._hole = None if holes is None else holes.ravel().copy()
        # the cells a move may enter: free ones and holes
        free = self.layout.free if holes is None else self.layout.free | holes
        nx, ny = free.shape
        coords = np.stack(np.unravel_index(np.arange(free.size), free.shape), axis=1)
        self._coords = coords
        obs = np.concatenate([coords.astype(np.float32), neighbour_bits(free, coords)], axis=1)
        self._obs_table = obs
        target = coords[:, None, :] + ACTION_MOVES[None, :, :]
        inside = ((target[..., 0] >= 0) & (target[..., 0] < nx) & (target[..., 1] >= 0)) & (
            target[..., 1] < ny
        )
        clipped = np.clip(target, 0, [nx - 1, ny - 1])
        allowed = inside & free[clipped[..., 0], clipped[..., 1]]
        target_index = clipped[..., 0] * ny + clipped[..., 1]
        self._next = np.where(allowed, target_index, np.arange(free.size)[:, None])
        self._goal = self.start_space.goal_index
        self.cells = np.zeros(0, dtype=np.int64)
        # max(·, 1): a one-row or one-column maze still gets a non-degenerate bound.
        high = np.concatenate([[max(nx - 1, 1), max(ny - 1, 1)], np.ones(8)]).astype(np.float32)
        self.observation_space = gym.spaces.Box(
            low=np.zeros(10, dtype=np.float32), high=high, dtype=np.float32
        )
        self.action_space = gym.spaces.Discrete(4)

    def seed(self, seed: int | list[int] | None) -> None:
        """Restart the slip's generator from ``seed`` (``train`` calls it with a stream of the
        run's seed, one per task instance); without slip nothing is drawn from it."""
        self.rng = np.random.default_rng(seed)

    @property
    def default_start(self) -> np.ndarray | None:
        """The layout's ``S`` cell, where a Gymnasium ``reset()`` without a start begins (its
        centre); None when the layout has no ``S`` (then such a reset is uniform)."""
        start = self.layout.start
        return None if start is None else np.asarray(start, dtype=np.float64)

    @property
    def num_envs(self) -> int:
        return int(self.cells.shape[0])

    @property
    def controllable(self) -> np.ndarray:
        """s̄ of every episode: its (x, y) as floats, shape (n, 2)."""
        return self._coords[self.cells].astype(np.float64)

    def _cells_of(self, starts: np.ndarray) -> np.ndarray:
        starts = np.asarray(starts)
        cells = self.start_space.cell_index(starts)
        if np.any(cells < 0) or not np.all(self.layout.free.ravel()[np.maximum(cells, 0)]):
            bad = starts[(cells < 0) | ~self.layout.free.ravel()[np.maximum(cells, 0)]][0]
            cell = self.start_space.cell_index(bad[None])[0]
            if self._hole is not None and cell >= 0 and self._hole[cell]:
                raise UserError(
                    f"start {tuple(bad.tolist())} lies in a hole; starts are free cells"
                )
            self.start_space.check_start(bad)  # raises the user-facing message
        return cells

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Begin one episode per row of ``starts`` (N, 2); returns observations (N, 10)."""
        self.cells = self._cells_of(starts).copy()
        return self._obs_table[self.cells]

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Restart the episodes ``index`` from ``starts``; returns their observations."""
        self.cells[index] = self._cells_of(starts)
        return self._obs_table[self.cells[index]]

    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every episode one step; reaching the goal is a success and terminal, and so
        (a failure) is falling into a hole."""
        before = self.cells
        moves = np.asarray(actions, dtype=np.int64)
        if self.slip > 0.0:
            # one uniform per episode: below 1 - p the move stands, else to one side or the other
            u = self.rng.random(moves.shape[0])
            side = np.where(u < 1.0 - self.slip * 0.5, 1, 3)  # +90° or -90°
            moves = np.where(u < 1.0 - self.slip, moves, (moves + side) % 4)
        self.cells = self._next[before, moves]
        success = self.cells == self._goal
        if self.success_rule == "enter":
            # Success means moving into the goal cell (docs/paper-settings.md §9): an agent that
            # starts in the goal and bumps into a wall stays put and has not reached it.
            success &= before != self._goal
        terminated = success if self._hole is None else success | self._hole[self.cells]
        return StepResult(
            self._obs_table[self.cells], success.astype(np.float32), terminated, success
        )

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = (x, y) of observations: their first two entries."""
        return np.asarray(obs, dtype=np.float64)[:, :2].copy()

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Observations of arbitrary (x, y) states, for probing value functions."""
        return self._obs_table[self._cells_of(states)]


def check_slip(slip: object) -> float:
    """A slip probability: a number in [0, 1), else a one-line :class:`UserError`."""
    if isinstance(slip, bool) or not isinstance(slip, (int, float)) or not 0.0 <= slip < 1.0:
        raise UserError(
            f"slip must be a probability in [0, 1) (FrozenLake's slippery ice is 2/3), got {slip!r}"
        )
    return float(slip)


@dataclass
class MazeSettings:
    """The options every layout maze has (a run's ``task_options``)."""

    layout: str | None = field(
        default=None,
        metadata={"help": "ASCII maze layout file (default: the paper's 30 × 20 maze)"},
    )
    horizon: int = field(default=100, metadata={"help": "episode length T"})


@dataclass
class DiscreteMazeSettings(MazeSettings):
    """The discrete maze's options (a run's ``task_options``)."""

    success_rule: str = field(
        default="enter",
        metadata={
            "help": "success at the goal: 'enter' (a step must move into the goal, the paper's "
            "rule) or 'stay' (ending a step on it counts, e.g. a bump into a wall from a start "
            "on the goal)",
            "choices": SUCCESS_RULES,
        },
    )
    slip: float = field(
        default=0.0,
        metadata={
            "help": "probability that a move goes to either side of the intended one instead "
            "(FrozenLake's slippery ice: 2/3; 0, the paper's maze, draws nothing)"
        },
    )

    def __post_init__(self) -> None:
        check_slip(self.slip)


@register_task(
    "maze-discrete",
    DiscreteMazeSettings,
    "the paper's discrete maze (§5.1): 4 moves, goal (25, 1), T = 100",
)
def make_discrete_maze(settings: DiscreteMazeSettings) -> DiscreteMaze:
    return DiscreteMaze(
        layout=settings.layout,
        horizon=settings.horizon,
        success_rule=settings.success_rule,
        slip=settings.slip,
    )
