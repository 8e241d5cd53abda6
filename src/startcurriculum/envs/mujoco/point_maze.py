"""The MuJoCo point mass in the G-shaped maze of the paper's §5.2.5 (Fig. 6a), batched.

Settings: docs/paper-settings.md §3. The model is built in code with ``mujoco.MjSpec``:

- **Maze**: a :class:`~startcurriculum.envs.layout.MazeLayout` of blocks, the paper's 7 × 7 by
  default (:data:`G_MAZE`); the block in row i and column j (layout cell (x, y) = (j, i)) is a
  box of side 2 centred at (2j, 2i). Contiguous blocks of a row are merged into one box: the
  same solid, fewer geoms for the collision pass.
- **Agent**: a ball of radius 0.5 on two slide joints (qpos = its (x, y)), driven by force
  actuators with control range ±5 (gear 1). Simulator timestep 0.02, 5 substeps per step, so
  one step lasts 0.1. No gravity acts on the two slide joints, and there is no floor.
- **Mass**: the paper does not give it (nor do the settings). With the density 100 of the
  rllab point model a 0.5-radius ball weighs 52 and reaches at most 0.1 per unit time², too
  slow to cover the ~32 units from the default start within T = 500 steps even at full force;
  our default of 10 (``mass``) lets a full-force policy do it in about 250–350 steps.
- **Success**: the ball's (x, y) within 0.5 (Euclidean) of the goal, (10, 10); reward 1 on that
  step and the episode terminates. T = 500.
- **Observation** (12-D float32): qpos (2), qvel (2), then 8 wall flags, one per direction in
  the mazes' neighbour order (NW, N, NE, W, E, SW, S, SE; see
  :func:`~startcurriculum.envs.grid.discrete_maze.neighbour_bits`): 1 when a block lies within 0.75
  of the ball's centre along that ray (the segment p → p + 0.75·u touches a block).
- **Starts** (:class:`~startcurriculum.spaces.BoxStartSpace`): (x, y) in [-1, 13]², feasible
  when at least 1.5 per axis (Chebyshev: block half-size 1 plus the ball's radius) from every
  block centre; velocity 0. The map has 56 × 56 cells of 0.25; the initial starts are the four
  cells around the goal, (43, 43)–(44, 44).

Batched stepping: :class:`~startcurriculum.envs.mujoco.mujoco_maze.BatchedRollout` (one
:class:`mujoco.rollout.Rollout` call per policy step for the whole batch, in C; a batch steps
exactly as its episodes would alone).

Wall flags without ray casts: the blocks tile a lattice of 2 × 2 cells and a ray of length
0.75 < 2 crosses at most one cell boundary per axis, so the cells it passes through are the
ball's own (always free: the ball's centre stays at least its radius from every block) and,
in the order the boundaries are crossed, the side cells and the diagonal cell — the same
test as the continuous maze's collision rule, over (n, 8) arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import gymnasium as gym
import numpy as np

from startcurriculum.envs.base import StepResult, TaskEnv
from startcurriculum.envs.grid.discrete_maze import NEIGHBOUR_OFFSETS
from startcurriculum.envs.layout import MazeLayout, load_layout, parse_layout
from startcurriculum.envs.mujoco.mujoco_maze import (
    BatchedRollout,
    RowSteps,
    add_blocks,
    chebyshev_clear,
    check_threads,
    checked_positions,
    positive,
    require_mujoco,
)
from startcurriculum.envs.registry import register_task
from startcurriculum.spaces import BoxStartSpace

if TYPE_CHECKING:
    import mujoco

#: the paper's G-shaped maze, top row y = 12 (docs/paper-settings.md §3)
G_MAZE = parse_layout(
    "#######\n#....G#\n#.#####\n#.#S..#\n#.###.#\n#.....#\n#######\n", name="g-maze"
)
BLOCK_SIZE = 2.0
BALL_RADIUS = 0.5
CONTROL_RANGE = 5.0
TIMESTEP = 0.02
SUBSTEPS = 5
GOAL_TOLERANCE = 0.5
WALL_SENSOR_RANGE = 0.75
CELL_SIZE = 0.25
#: the 8 sensor directions (1, 8, 2) and each ray's reach (the range along the direction)
_SENSOR_SIGN = NEIGHBOUR_OFFSETS[None].astype(np.float64)
_SENSOR_REACH = (
    WALL_SENSOR_RANGE * _SENSOR_SIGN / np.linalg.norm(_SENSOR_SIGN, axis=2, keepdims=True)
)
#: a start keeps at least this far per axis from every block centre (half-size + radius)
START_MARGIN = BLOCK_SIZE / 2 + BALL_RADIUS
#: how far the ball of a restarted state may overlap a block (soft-contact penetration)
CONTACT_TOLERANCE = 0.01


def build_model(layout: MazeLayout, mass: float) -> mujoco.MjModel:
    """The MuJoCo model of the ball in the maze (``mujoco.MjModel``)."""
    mujoco = require_mujoco()
    spec = mujoco.MjSpec()
    spec.modelname = "point-maze"
    spec.option.timestep = TIMESTEP
    spec.option.gravity = [0.0, 0.0, 0.0]
    off = mujoco.mjtDisableBit
    # Parts of the pipeline the model has nothing for (the controls are clipped before they
    # reach MuJoCo); islands and the mid-phase only cost time with one body.
    spec.option.disableflags = int(
        off.mjDSBL_EQUALITY
        | off.mjDSBL_FRICTIONLOSS
        | off.mjDSBL_LIMIT
        | off.mjDSBL_SPRING
        | off.mjDSBL_DAMPER
        | off.mjDSBL_SENSOR
        | off.mjDSBL_CLAMPCTRL
        | off.mjDSBL_ISLAND
        | off.mjDSBL_MIDPHASE
        | off.mjDSBL_FILTERPARENT
    )
    world = spec.worldbody
    add_blocks(spec, ~layout.free, BLOCK_SIZE, BLOCK_SIZE)
    ball = world.add_body(name="ball", pos=[0.0, 0.0, BALL_RADIUS])
    sphere = ball.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[BALL_RADIUS, 0.0, 0.0],
        mass=mass,
        rgba=[0.8, 0.3, 0.2, 1.0],
    )
    sphere.contype, sphere.conaffinity = 1, 0
    for axis, name in (([1.0, 0.0, 0.0], "x"), ([0.0, 1.0, 0.0], "y")):
        ball.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
        spec.add_actuator(
            name=f"force_{name}",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=[-CONTROL_RANGE, CONTROL_RANGE],
            ctrllimited=True,
            gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    return spec.compile()


class PointMaze(RowSteps):
    """A batch of point-mass maze episodes, a :class:`~startcurriculum.envs.base.VectorTask`.

    Parameters
    ----------
    layout:
        ``None`` (the paper's G-maze), a :class:`MazeLayout`, or an ASCII layout file; each
        ``#`` is a 2 × 2 block, ``G`` the goal, ``S`` the default start.
    horizon:
        Episode length T (paper: 500).
    mass:
        The ball's mass (not in the paper; see the module docstring).
    threads:
        Worker threads of the rollout pool; 1 steps on the calling thread.
    cell_size:
        Side of the start space's cells (paper: 0.25, 56 × 56 over [−1, 13]²): the cells of
        the PMM, of SG's gradient and of the grid evaluation. It must divide the box's 14.
    goal_tolerance:
        Success radius around the goal (paper: 0.5).
    horizon_is_terminal:
        rllab, which the authors' released implementation trains with, ends every path at
        the horizon and bootstraps with 0 there: the time limit is part of the task, as in
        the mazes (the default, True). False bootstraps the critic at the horizon instead.
    """

    horizon_is_terminal: bool
    control_range = CONTROL_RANGE
    #: RC's walks run the dynamics (velocity carries over), reset once per walk at its seed:
    #: that is RC's own Brownian motion on its MuJoCo tasks. The mazes' per-step velocity
    #: reset would confine a walk here: a step from rest under a 𝒩(0, 1) force moves the
    #: 10-mass ball 0.0005, so 50 steps would stay inside the seed's 0.25 cell.
    walk_resets_state = False

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 500,
        mass: float = 10.0,
        threads: int = 1,
        cell_size: float = CELL_SIZE,
        goal_tolerance: float = GOAL_TOLERANCE,
        horizon_is_terminal: bool = True,
    ):
        require_mujoco()
        self.horizon = positive("horizon", horizon, int)
        self.mass = positive("mass", mass)
        self.threads = positive("threads", threads, int)
        self.cell_size = positive("cell_size", cell_size)
        self.goal_tolerance = positive("goal_tolerance", goal_tolerance)
        self.horizon_is_terminal = bool(horizon_is_terminal)
        if layout is None:
            layout = G_MAZE
        elif not isinstance(layout, MazeLayout):
            layout = load_layout(layout)
        self.layout = layout.require_no_holes("the point maze")
        nx, ny = layout.shape
        blocked = ~layout.free
        self._block_centres = BLOCK_SIZE * np.argwhere(blocked).astype(np.float64)
        # A ring of blocks around the lattice: a sensor ray never indexes outside.
        pad = np.ones((nx + 2, ny + 2), dtype=bool)
        pad[1:-1, 1:-1] = blocked
        self._blocked_pad = pad
        self._goal = BLOCK_SIZE * np.asarray(layout.goal, dtype=np.float64)
        low = np.full(2, -BLOCK_SIZE / 2)
        high = BLOCK_SIZE * np.array([nx, ny], dtype=np.float64) - BLOCK_SIZE / 2
        around = np.round((self._goal - low) / self.cell_size).astype(np.int64)
        initial = np.array([[around[0] + dx, around[1] + dy] for dx in (-1, 0) for dy in (-1, 0)])
        self.start_space = BoxStartSpace(
            low=low,
            high=high,
            feasible=self.is_feasible,
            cell_size=self.cell_size,
            goal=self._goal,
            initial_cells=initial,
        )
        self.model = build_model(layout, self.mass)
        self._sim = BatchedRollout(self.model, SUBSTEPS, self.threads)
        self._qpos, self._qvel = self._sim.qpos, self._sim.qvel
        obs_low = np.concatenate([low, [-np.inf, -np.inf], np.zeros(8)]).astype(np.float32)
        obs_high = np.concatenate([high, [np.inf, np.inf], np.ones(8)]).astype(np.float32)
        self.observation_space = gym.spaces.Box(obs_low, obs_high, dtype=np.float32)
        # Forces; a Gaussian policy's raw output outside the box is clipped to it.
        self.action_space = gym.spaces.Box(
            -CONTROL_RANGE, CONTROL_RANGE, shape=(2,), dtype=np.float32
        )

    def close(self) -> None:
        """Stop the rollout pool's threads (also done when the task is collected)."""
        self._sim.close()

    # -- geometry -------------------------------------------------------------------------
    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        """True where (x, y) keeps at least 1.5 per axis from every block centre."""
        return chebyshev_clear(states, self._block_centres, START_MARGIN)

    def wall_flags(self, positions: np.ndarray) -> np.ndarray:
        """(N, 8) float32: 1 where a block lies within 0.75 of (x, y) along each of the 8
        directions (NW, N, NE, W, E, SW, S, SE). Positions must lie outside every block."""
        p = np.asarray(positions, dtype=np.float64).reshape(-1, 1, 2)
        sign, reach = _SENSOR_SIGN, _SENSOR_REACH
        # Lattice cell h of p (cell k spans [2k - 1, 2k + 1)), boundary ahead 2h + s.
        h = np.floor((p + BLOCK_SIZE / 2) / BLOCK_SIZE)
        boundary = BLOCK_SIZE * h + sign * (BLOCK_SIZE / 2)
        moving = sign != 0.0
        # Crossing time along the ray, 2 (= never) where the ray stops short of the boundary.
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(moving, (boundary - p) / reach, 2.0)
        t = np.where(t <= 1.0, t, 2.0)
        tx, ty = t[..., 0], t[..., 1]
        hx = h[..., 0].astype(np.int64) + 1  # padded indices
        hy = h[..., 1].astype(np.int64) + 1
        sx, sy = sign[..., 0].astype(np.int64), sign[..., 1].astype(np.int64)
        pad = self._blocked_pad
        side_x = pad[hx + sx, hy] & (tx <= 1.0) & (tx <= ty)
        side_y = pad[hx, hy + sy] & (ty <= 1.0) & (ty <= tx)
        diagonal = pad[hx + sx, hy + sy] & (tx <= 1.0) & (ty <= 1.0)
        return (side_x | side_y | diagonal).astype(np.float32)

    # -- state ----------------------------------------------------------------------------
    @property
    def _state(self) -> np.ndarray:
        return self._sim.state

    @property
    def default_start(self) -> np.ndarray | None:
        """The layout's ``S`` block, (6, 6) in the G-maze; None without one."""
        start = self.layout.start
        return None if start is None else BLOCK_SIZE * np.asarray(start, dtype=np.float64)

    @property
    def num_envs(self) -> int:
        return self._sim.num_envs

    @property
    def controllable(self) -> np.ndarray:
        """s̄ of every episode: the ball's (x, y), shape (n, 2), a copy."""
        return self._state[:, self._qpos : self._qpos + 2].copy()

    @property
    def velocity(self) -> np.ndarray:
        """(vx, vy) of every episode, shape (n, 2), a copy."""
        return self._state[:, self._qvel : self._qvel + 2].copy()

    def _checked(self, starts: np.ndarray) -> np.ndarray:
        """Starts the task may reset to (see :func:`~.mujoco_maze.checked_positions`)."""
        return checked_positions(
            starts,
            self.start_space,
            self._block_centres,
            BLOCK_SIZE / 2,
            BALL_RADIUS,
            CONTACT_TOLERANCE,
            START_MARGIN,
            "the ball",
        )

    def _observation(self, states: np.ndarray) -> np.ndarray:
        pos = states[:, self._qpos : self._qpos + 2]
        obs = np.empty((states.shape[0], 12), dtype=np.float32)
        obs[:, 0:2] = pos
        obs[:, 2:4] = states[:, self._qvel : self._qvel + 2]
        obs[:, 4:] = self.wall_flags(pos)
        return obs

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Begin one episode per row of ``starts`` (N, 2), velocity 0; observations (N, 12)."""
        starts = self._checked(starts)
        if starts.shape[0] != self.num_envs:
            self._sim.allocate(starts.shape[0])
        self._state.fill(0.0)
        self._state[:, self._qpos : self._qpos + 2] = starts
        return self._observation(self._state)

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Restart the episodes ``index`` from ``starts`` (velocity 0); their observations."""
        starts = self._checked(starts)
        index = np.asarray(index, dtype=np.int64)
        fresh = np.zeros((index.shape[0], self._sim.nstate))
        fresh[:, self._qpos : self._qpos + 2] = starts
        self._state[index] = fresh
        return self._observation(fresh)

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = (x, y) of observations: their first two entries (float32 there)."""
        return np.asarray(obs, dtype=np.float64)[:, :2].copy()

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Observations at positions (N, 2) with velocity 0, for probing value functions;
        a position inside a wall block is a :class:`UserError`."""
        states = self._checked(states)
        full = np.zeros((states.shape[0], self._sim.nstate))
        full[:, self._qpos : self._qpos + 2] = states
        return self._observation(full)

    # -- dynamics -------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every episode by one step (5 substeps of 0.02) under the forces
        ``actions`` (N, 2), clipped to ±5; reaching the goal is a success and terminal."""
        return self._outcome(self._advance_all(actions))

    def _outcome(self, states: np.ndarray) -> StepResult:
        pos = states[:, self._qpos : self._qpos + 2]
        offset = pos - self._goal
        success = np.einsum("ij,ij->i", offset, offset) <= self.goal_tolerance**2
        return StepResult(self._observation(states), success.astype(np.float32), success, success)


class PointGMazeEnv(TaskEnv):
    """The point mass in the G-maze as a Gymnasium environment (``startcurriculum/PointGMaze-v0``).

    ``reset(options={"start": (x, y)})`` starts there with velocity 0 (a start inside a wall
    block, or closer than 1.5 per axis to one's centre, is a :class:`UserError`); without a
    start, at S = (6, 6). Actions are forces Box(-5, 5, (2,)); episodes end on the goal
    (terminated, ``info["is_success"]``) or after ``horizon`` steps (truncated).
    """

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 500,
        mass: float = 10.0,
        render_mode: str | None = None,
    ):
        super().__init__(PointMaze(layout=layout, horizon=horizon, mass=mass), render_mode)


@dataclass
class PointMazeSettings:
    """The point maze's options (a run's ``task_options``) and its baselines' constants."""

    #: this task's defaults for the settings of components (docs/paper-settings.md
    #: §7, §9): RC's N_new, N_old, T_B and M for the point mass, SAGG-RIAC's 300 new starts
    component_defaults: ClassVar[dict[str, dict[str, object]]] = {
        "rc": {"n_new": 200, "n_old": 100, "walk_steps": 50, "walk_states": 10000},
        "asp-rc": {"n_new": 200, "n_old": 100, "walk_steps": 50, "walk_states": 10000},
        "sagg-riac": {"new_starts": 300},
    }

    layout: str | None = field(
        default=None,
        metadata={"help": "ASCII layout file of 2 × 2 blocks (default: the paper's G-maze)"},
    )
    horizon: int = field(default=500, metadata={"help": "episode length T"})
    mass: float = field(
        default=10.0, metadata={"help": "the ball's mass (not in the paper; see point_maze.py)"}
    )
    threads: int = field(
        default=1, metadata={"help": "MuJoCo rollout threads per task (1: no pool)"}
    )
    cell_size: float = field(
        default=CELL_SIZE,
        metadata={
            "help": "side of the start cells: PMM, SG and the grid evaluation (paper: 0.25; "
            "must divide 14)"
        },
    )
    goal_tolerance: float = field(
        default=GOAL_TOLERANCE, metadata={"help": "success radius around the goal (paper: 0.5)"}
    )
    horizon_terminal: bool = field(
        default=True,
        metadata={"help": "the horizon ends the task: no bootstrap there (rllab's, our reading)"},
    )

    def __post_init__(self) -> None:
        positive("horizon", self.horizon, int)
        positive("mass", self.mass)
        positive("cell_size", self.cell_size)
        positive("goal_tolerance", self.goal_tolerance)
        check_threads(self.threads)


@register_task(
    "maze-point",
    PointMazeSettings,
    "the paper's MuJoCo point mass in the G-maze (§5.2.5): forces ±5, goal (10, 10), T = 500",
    # docs/paper-settings.md §4: the learner of the MuJoCo mazes
    run_defaults={
        "trpo": {"batch_size": 20000, "discount": 0.998, "max_kl": 5e-4, "damping": 5e-3},
    },
)
def make_point_maze(settings: PointMazeSettings) -> PointMaze:
    return PointMaze(
        layout=settings.layout,
        horizon=settings.horizon,
        mass=settings.mass,
        threads=settings.threads,
        cell_size=settings.cell_size,
        goal_tolerance=settings.goal_tolerance,
        horizon_is_terminal=settings.horizon_terminal,
    )
