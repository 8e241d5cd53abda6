"""The continuous maze of the paper's §5.2.1, vectorized: many episodes stepped at once.

Geometry: the walls of a :class:`MazeLayout`; cell (i, j) is the closed unit square
[i-0.5, i+0.5] × [j-0.5, j+0.5] and the arena is (-0.5, nx-0.5) × (-0.5, ny-0.5), i.e.
(-0.5, 29.5) × (-0.5, 19.5) for the paper's maze. State per episode: (vx, vy, x, y).

Dynamics of one step (docs/paper-settings.md §2, §9), with ``action`` the policy's raw 2-D output:

- acceleration a = clip(100 · action, -100, 100); in the asymmetric variant every component
  a_k ≤ 0 is multiplied by ``asymmetry`` (0.25 by default), positive components unchanged;
- v ← clip(v + a · dt, -10, 10) and p_new = p + v · dt with the *new* velocity, dt = 0.1, so a
  step moves at most one cell length per axis;
- if the segment p → p_new enters a wall cell or leaves the arena, the agent stops
  (1 − 2·10⁻³) of the way to the *first* such crossing along the segment and both velocity
  components become 0; touching a wall never ends the episode;
- success is tested on the position the step ends in: |x − gx| ≤ 0.5 and |y − gy| ≤ 0.5 for the
  goal cell (gx, gy); reward 1 on that step and the episode terminates.

Observation (12-D float32): vx, vy, x, y, then the 8 neighbour bits of the agent's cell, in
the discrete maze's order (see :func:`~startcurriculum.envs.grid.discrete_maze.neighbour_bits`).

The agent's cell is ``floor(p + 0.5)`` per axis: the same rule as
:meth:`GridStartSpace.cell_coords <startcurriculum.spaces.GridStartSpace.cell_coords>`, so a
point on a boundary belongs to the cell above/right of it (``round`` half up). The dynamics keep
the invariant that this cell is free (every state is a feasible start), which is what makes
the collision test below local.

Collision test (vectorized, no loop over episodes or walls). Because |v · dt| ≤ 1, the segment
crosses at most one cell boundary per axis: the boundary b_k = h_k ± 0.5 of the current cell
h_k in the direction of motion (a point that sits on its cell's lower boundary and moves down
crosses it at t = 0). Per episode the crossing times t_x, t_y ∈ [0, 1] give the order in which
the side cells (h_x ± 1, h_y), (h_x, h_y ± 1) and the diagonal cell are entered, and the step is
cut at the first crossing that enters a blocked cell (out of the grid counts as blocked):

- t_x < t_y: the agent enters (h_x+s_x, h_y) at t_x, then the diagonal cell at t_y;
- t_y < t_x: it enters (h_x, h_y+s_y) at t_y, then the diagonal cell at t_x;
- t_x = t_y (the segment runs exactly through a cell corner): **ties are blocked
  conservatively** — the step stops at the corner if *any* of the two side cells or the
  diagonal cell is blocked, i.e. whenever either ordering of the two crossings would have been
  blocked. A point agent therefore never slips through a corner where two walls meet
  diagonally, nor grazes a wall's corner; both are measure-zero events under a stochastic
  policy.

A segment that ends exactly on a boundary counts as crossing it (t = 1), so the agent is never
left on the face of a wall cell whose interior it would be assigned to. Finally a guard re-checks
the cell of every new position and keeps the old position (velocity 0) where floating-point
rounding of the stopping point would have put it in a blocked cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from startcurriculum.envs.base import StepResult
from startcurriculum.envs.grid.discrete_maze import MazeSettings, neighbour_bits
from startcurriculum.envs.layout import MazeLayout, resolve_layout
from startcurriculum.envs.registry import register_task
from startcurriculum.errors import UserError
from startcurriculum.spaces import GridStartSpace

DT = 0.1
ACTION_SCALE = 100.0
MAX_ACCELERATION = 100.0
MAX_SPEED = 10.0
# Fraction of the way to the first wall crossing at which a blocked step stops
# (docs/paper-settings.md §9).
STOP_FRACTION = 1.0 - 2e-3


def _check_asymmetry(asymmetry: float) -> float:
    try:
        value = float(asymmetry)
    except (TypeError, ValueError):
        raise UserError(f"asymmetry must be a number in (0, 1], got {asymmetry!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise UserError(
            f"asymmetry must be in (0, 1] (the factor on non-positive accelerations), "
            f"got {asymmetry!r}"
        )
    return value


class ContinuousMaze:
    """A batch of continuous-maze episodes. ``reset(starts)`` begins len(starts) episodes.

    Parameters
    ----------
    layout:
        ``None`` (the paper's maze), a :class:`MazeLayout`, or the path of an ASCII layout file.
    horizon:
        Episode length T; the rollout code truncates episodes there.
    asymmetric:
        Use the asymmetric dynamics of the paper's Fig. 5b.
    asymmetry:
        The factor on non-positive acceleration components when ``asymmetric`` (in (0, 1]).
    """

    observation_dim = 12
    action_dim = 2
    discrete_actions = False
    #: the paper's finite-horizon setting: no bootstrap at T (docs/paper-settings.md §9)
    horizon_is_terminal = True
    #: RC's walks reset the velocity to 0 before every walk step (docs/paper-settings.md §9)
    walk_resets_state = True

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 100,
        asymmetric: bool = False,
        asymmetry: float = 0.25,
    ):
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon <= 0:
            raise UserError(f"horizon must be a positive number of steps, got {horizon!r}")
        self.asymmetry = _check_asymmetry(asymmetry)
        self.asymmetric = bool(asymmetric)
        self.layout = resolve_layout(layout).require_no_holes("the continuous maze")
        self.horizon = int(horizon)
        self.start_space = GridStartSpace(
            free=self.layout.free, goal=self.layout.goal, continuous=True
        )
        free = self.layout.free
        nx, ny = free.shape
        # A grid padded with one ring of blocked cells: a step reaches at most one cell past
        # the agent's (always in-grid) cell, so every look-up index is valid and the arena
        # edge is just another wall.
        self._stride = ny + 2
        padded = np.zeros((nx + 2, ny + 2), dtype=bool)
        padded[1:-1, 1:-1] = free
        self._free_pad = padded.ravel()
        bits = np.zeros((nx + 2, ny + 2, 8), dtype=np.float32)
        coords = np.stack(np.unravel_index(np.arange(free.size), free.shape), axis=1)
        bits[1:-1, 1:-1] = neighbour_bits(free, coords).reshape(nx, ny, 8)
        self._bits_pad = bits.reshape(-1, 8)
        self._goal = np.asarray(self.layout.goal, dtype=np.float64)
        self._allocate(0)
        low_pos, high_pos = self.start_space.low, self.start_space.high
        low = np.concatenate([[-MAX_SPEED, -MAX_SPEED], low_pos, np.zeros(8)])
        high = np.concatenate([[MAX_SPEED, MAX_SPEED], high_pos, np.ones(8)])
        self.observation_space = gym.spaces.Box(
            low=low.astype(np.float32), high=high.astype(np.float32), dtype=np.float32
        )
        # Values outside the box are accepted and clipped after the ×100 scaling, as a
        # Gaussian policy's raw output would be.
        self.action_space = gym.spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)

    # -- state --------------------------------------------------------------------------
    def _allocate(self, n: int) -> None:
        """(Re)allocate the per-episode state and the step's scratch buffers for n episodes."""
        self._pos = np.zeros((n, 2))
        self._vel = np.zeros((n, 2))
        self._cell = np.zeros(n, dtype=np.int64)  # padded flat index of floor(p + 0.5)
        self._acc = np.empty((n, 2))
        self._new = np.empty((n, 2))
        self._tmp = np.empty((n, 2))
        self._sign = np.empty((n, 2))
        self._t = np.empty((n, 2))
        self._crossed = np.empty((n, 2), dtype=bool)

    @property
    def default_start(self) -> np.ndarray | None:
        """The layout's ``S`` cell, where a Gymnasium ``reset()`` without a start begins (its
        centre); None when the layout has no ``S`` (then such a reset is uniform)."""
        start = self.layout.start
        return None if start is None else np.asarray(start, dtype=np.float64)

    @property
    def num_envs(self) -> int:
        return int(self._pos.shape[0])

    @property
    def controllable(self) -> np.ndarray:
        """s̄ of every episode: its position (x, y), shape (n, 2), a copy."""
        return self._pos.copy()

    @property
    def velocity(self) -> np.ndarray:
        """(vx, vy) of every episode, shape (n, 2), a copy."""
        return self._vel.copy()

    def _checked(self, starts: np.ndarray) -> np.ndarray:
        """Starts as an (N, 2) float array, every row feasible, else the user-facing error."""
        starts = np.asarray(starts, dtype=np.float64)
        if starts.ndim != 2 or starts.shape[1] != 2:
            raise UserError(f"starts must be an array of (x, y) rows, got shape {starts.shape}")
        finite = np.isfinite(starts).all(axis=1)
        if not finite.all():
            raise UserError(f"start {tuple(starts[~finite][0].tolist())} is not a finite position")
        ok = self.start_space.is_feasible(starts)
        if not ok.all():
            self.start_space.check_start(starts[~ok][0])  # raises the user-facing message
        return starts

    def _cells_of(self, positions: np.ndarray) -> np.ndarray:
        """Padded flat cell index of floor(p + 0.5) for feasible positions (N, 2)."""
        h = np.floor(positions + 0.5).astype(np.int64)
        return (h[:, 0] + 1) * self._stride + (h[:, 1] + 1)

    def _observation(self, vel: np.ndarray, pos: np.ndarray, cells: np.ndarray) -> np.ndarray:
        obs = np.empty((pos.shape[0], 12), dtype=np.float32)
        obs[:, 0:2] = vel
        obs[:, 2:4] = pos
        obs[:, 4:] = self._bits_pad[cells]
        return obs

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Begin one episode per row of ``starts`` (N, 2), velocity 0; observations (N, 12)."""
        starts = self._checked(starts)
        n = starts.shape[0]
        if n != self._pos.shape[0]:
            self._allocate(n)
        self._pos[:] = starts
        self._vel.fill(0.0)
        self._cell[:] = self._cells_of(starts)
        return self._observation(self._vel, self._pos, self._cell)

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Restart the episodes ``index`` from ``starts`` (velocity 0); their observations."""
        starts = self._checked(starts)
        index = np.asarray(index, dtype=np.int64)
        self._pos[index] = starts
        self._vel[index] = 0.0
        self._cell[index] = self._cells_of(starts)
        return self._observation(self._vel[index], self._pos[index], self._cell[index])

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = (x, y) of observations (entries 2, 3; float32 there, so within ~1e-6 of
        :attr:`controllable`, which the built-in loop uses)."""
        return np.asarray(obs, dtype=np.float64)[:, 2:4].copy()

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Observations of arbitrary positions (N, 2) at velocity 0, for probing value
        functions; infeasible positions are a :class:`UserError`."""
        states = self._checked(states)
        return self._observation(np.zeros_like(states), states, self._cells_of(states))

    # -- dynamics -----------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every episode one step; reaching the goal cell is a success and terminal.

        ``actions`` (N, 2) are the policy's raw outputs; see the module docstring for the
        dynamics and the collision rule.
        """
        actions = np.asarray(actions)
        pos, vel, acc = self._pos, self._vel, self._acc
        if actions.shape != pos.shape:
            raise ValueError(f"actions must have shape {pos.shape}, got {actions.shape}")
        new, tmp, sign, t, crossed = self._new, self._tmp, self._sign, self._t, self._crossed

        # Acceleration, velocity, tentative displacement (kept in `new` until the end).
        np.multiply(actions, ACTION_SCALE, out=acc)
        # NaN would survive the clips and corrupt the state (±inf is clipped like any number).
        if np.isnan(acc).any():
            raise ValueError("actions contain NaN")
        np.clip(acc, -MAX_ACCELERATION, MAX_ACCELERATION, out=acc)
        if self.asymmetric:
            # Zero stays zero, so scaling only the negative components is the same rule.
            np.multiply(acc, self.asymmetry, out=acc, where=acc < 0.0)
        acc *= DT
        vel += acc
        np.clip(vel, -MAX_SPEED, MAX_SPEED, out=vel)
        disp = np.multiply(vel, DT, out=acc)  # acc is free again: reuse it for v·dt
        np.add(pos, disp, out=new)

        # The boundary ahead on each axis: b = h + s/2 with h = floor(p + 0.5), s = sign(d).
        np.sign(disp, out=sign)
        np.add(pos, 0.5, out=tmp)
        np.floor(tmp, out=tmp)  # h, as floats
        h = tmp
        stride = self._stride
        cell = self._cell
        side = sign.astype(np.int64)
        step_x = side[:, 0] * stride
        step_y = side[:, 1]
        free_x = self._free_pad[cell + step_x]  # (h_x + s_x, h_y)
        free_y = self._free_pad[cell + step_y]  # (h_x, h_y + s_y)
        free_d = self._free_pad[cell + step_x + step_y]  # diagonal
        np.multiply(sign, 0.5, out=t)
        h += t  # now the boundary b
        # Crossed when the end point reaches or passes b in the direction of motion.
        np.subtract(new, h, out=t)
        t *= sign
        np.greater_equal(t, 0.0, out=crossed)
        crossed &= sign != 0.0
        # Crossing time (b - p) / d, 2 (= never) where not crossed; ≥ 0 against rounding.
        np.subtract(h, pos, out=h)
        t.fill(2.0)
        np.divide(h, disp, out=t, where=crossed)
        np.maximum(t, 0.0, out=t)
        tx, ty = t[:, 0], t[:, 1]
        # The earliest crossing into a blocked cell, in the order the cells are entered. A
        # term > 1 (no crossing on that axis, t = 2) never counts: the fraction is capped at 1.
        t_block = np.where(~free_x & (tx <= ty), tx, np.inf)
        np.minimum(t_block, np.where(~free_y & (ty <= tx), ty, np.inf), out=t_block)
        both = crossed[:, 0] & crossed[:, 1] & ~free_d
        np.minimum(t_block, np.where(both, np.maximum(tx, ty), np.inf), out=t_block)
        # Fraction of the displacement actually travelled: 1 in free flight.
        t_block *= STOP_FRACTION
        np.minimum(t_block, 1.0, out=t_block)
        blocked = t_block < 1.0
        np.multiply(disp, t_block[:, None], out=disp)
        np.add(pos, disp, out=new)
        new_cell = self._cells_of(new)
        # Guard: rounding of the stopping point must not leave the agent in a blocked cell.
        bad = ~self._free_pad[new_cell]
        if bad.any():
            new[bad] = pos[bad]
            new_cell[bad] = cell[bad]
            blocked |= bad
        np.copyto(vel, 0.0, where=blocked[:, None])
        pos[:] = new
        cell[:] = new_cell

        np.subtract(new, self._goal, out=tmp)
        np.abs(tmp, out=tmp)
        inside = tmp <= 0.5
        terminated = inside[:, 0] & inside[:, 1]
        obs = self._observation(vel, pos, cell)
        return StepResult(obs, terminated.astype(np.float32), terminated, terminated)


@dataclass
class ContinuousMazeSettings(MazeSettings):
    """The continuous maze's options (a run's ``task_options``): the maze's, plus the
    asymmetric dynamics."""

    asymmetric: bool = field(
        default=False,
        metadata={"help": "non-positive acceleration components × --asymmetry (Fig. 5b)"},
    )
    asymmetry: float = field(
        default=0.25, metadata={"help": "the asymmetric dynamics' factor, in (0, 1]"}
    )

    def __post_init__(self) -> None:
        _check_asymmetry(self.asymmetry)


@register_task(
    "maze-continuous",
    ContinuousMazeSettings,
    "the paper's continuous maze (§5.2): 2-D accelerations, goal cell (25, 1), T = 100",
)
def make_continuous_maze(settings: ContinuousMazeSettings) -> ContinuousMaze:
    return ContinuousMaze(
        layout=settings.layout,
        horizon=settings.horizon,
        asymmetric=settings.asymmetric,
        asymmetry=settings.asymmetry,
    )
