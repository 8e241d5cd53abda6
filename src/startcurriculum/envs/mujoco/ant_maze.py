"""The MuJoCo ant in the U-shaped maze of the paper's §5.2.6 (Fig. 6b), batched.

Settings: docs/paper-settings.md §4; our choices where they are silent: docs/settings.md
§5.2.6. The model is built in code with ``mujoco.MjSpec``:

- **Agent**: the standard ant, read at run time from the ``ant.xml`` that ships inside the
  installed ``gymnasium`` package (:func:`ant_xml`; nothing is copied into this repository)
  and attached to the maze's world spec: a torso sphere on a free joint, four legs of two
  hinges each, 8 motors with control range ±1 and gear 150. Simulator timestep 0.01 with the
  file's RK4 integrator, 5 substeps per step (0.05).
- **Maze**: a :class:`~startcurriculum.envs.layout.MazeLayout` of blocks, the paper's 5 × 5
  U-maze by default (:data:`U_MAZE`); the block in row i and column j (layout cell (x, y) =
  (j, i)) is a box of side 3 and height 6 centred at (3j, 3i), on a floor plane at z = 0.
- **Success**: the torso's (x, y) within 0.5 (Euclidean) of the goal, (3, 9); reward 1 on
  that step and the episode terminates. T = 2000.
- **Falls**: the paper and the settings say nothing. We end the episode as a failure (terminated,
  no success, reward 0) when the torso's height leaves [0.3, 2.0] or the state stops being
  finite, as the rllab ant of this line of work does (``fall_terminates``, ``healthy_z``).
- **Observation** (41-D float32): qpos (15: torso x, y, z, quaternion w, x, y, z, 8 joint
  angles), qvel (14), the torso's rotation matrix (9, row-major), the torso's position (3).
  s̄ = the torso's (x, y): observation entries 0 and 1.
- **Starts** (:class:`~startcurriculum.spaces.BoxStartSpace`): the torso's (x, y) in
  [-1.5, 13.5]², feasible when at least 2.25 per axis (Chebyshev: block half-size 1.5 plus
  0.75 for the ant) from every block centre. A reset puts the torso there at the model's rest
  pose (height 0.75, upright) with the 8 joint angles at rest plus U(-0.1, 0.1) and all 14
  velocities 0.1·𝒩(0, 1), drawn from the task's own generator (``seed``: the same seed gives
  the same resets). The map has 60 × 60 cells of 0.25; the initial starts are the four cells
  around the goal, (17, 41)–(18, 42).

Batched stepping: :class:`~startcurriculum.envs.mujoco.mujoco_maze.BatchedRollout` (one
:class:`mujoco.rollout.Rollout` call per policy step for the whole batch, in C); observations,
success and falls are computed over the batch in numpy.
"""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import gymnasium as gym
import numpy as np

from startcurriculum.envs.base import StepResult, TaskEnv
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
from startcurriculum.errors import UserError
from startcurriculum.spaces import BoxStartSpace

if TYPE_CHECKING:
    import mujoco

#: the paper's U-shaped maze, top row y = 12 (docs/paper-settings.md §4)
U_MAZE = parse_layout("#####\n#G..#\n###.#\n#S..#\n#####\n", name="u-maze")
BLOCK_SIZE = 3.0
BLOCK_HEIGHT = 6.0
CONTROL_RANGE = 1.0
TIMESTEP = 0.01
SUBSTEPS = 5
GOAL_TOLERANCE = 0.5
CELL_SIZE = 0.25
#: a start keeps at least this far per axis from every block centre (half-size + the ant)
START_MARGIN = BLOCK_SIZE / 2 + 0.75
#: the torso sphere's radius in Gymnasium's ant.xml
TORSO_RADIUS = 0.25
#: how far the torso of a restarted state may overlap a block (soft-contact penetration)
CONTACT_TOLERANCE = 0.05
#: torso heights outside this range are a fall (the rllab ant's healthy range, see above)
HEALTHY_Z = (0.3, 2.0)
JOINT_NOISE = 0.1
VELOCITY_NOISE = 0.1
INTEGRATORS = ("rk4", "euler", "implicitfast")
OBS_DIM = 41


def ant_xml() -> str:
    """The text of the ant model inside the installed ``gymnasium`` package."""
    try:
        return (
            importlib.resources.files("gymnasium.envs.mujoco") / "assets" / "ant.xml"
        ).read_text()
    except (ModuleNotFoundError, FileNotFoundError) as error:
        raise UserError(
            f"the ant maze needs gymnasium's MuJoCo assets (gymnasium/envs/mujoco/assets/"
            f"ant.xml): {error}"
        ) from None


def build_model(layout: MazeLayout, integrator: str = "rk4") -> mujoco.MjModel:
    """The MuJoCo model of the ant in the maze (``mujoco.MjModel``)."""
    mujoco = require_mujoco()
    if integrator not in INTEGRATORS:
        raise UserError(f"unknown integrator {integrator!r}; valid are: {', '.join(INTEGRATORS)}")
    kind = {
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[integrator]
    ant = mujoco.MjSpec.from_string(ant_xml())
    ant.option.integrator = kind  # the attach keeps the parent's option; no conflict to warn of
    spec = mujoco.MjSpec()
    spec.modelname = "ant-maze"
    spec.option.timestep = TIMESTEP
    spec.option.integrator = kind
    off = mujoco.mjtDisableBit
    # Parts of the pipeline the model has nothing for; the controls are clipped before they
    # reach MuJoCo. Joint limits and damping stay: the ant's hinges have both.
    spec.option.disableflags = int(
        off.mjDSBL_EQUALITY
        | off.mjDSBL_FRICTIONLOSS
        | off.mjDSBL_SPRING
        | off.mjDSBL_SENSOR
        | off.mjDSBL_CLAMPCTRL
        | off.mjDSBL_ISLAND
    )
    nx, ny = layout.shape
    half = BLOCK_SIZE * max(nx, ny) / 2 + BLOCK_SIZE
    floor = spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[half, half, 0.1],
        pos=[BLOCK_SIZE * (nx - 1) / 2, BLOCK_SIZE * (ny - 1) / 2, 0.0],
        rgba=[0.8, 0.9, 0.8, 1.0],
    )
    floor.contype, floor.conaffinity = 0, 1  # the ant's geoms touch it; the blocks need not
    add_blocks(spec, ~layout.free, BLOCK_SIZE, BLOCK_HEIGHT)
    spec.worldbody.add_frame().attach_body(ant.body("torso"), "ant-", "")
    return spec.compile()


def rotation_matrices(quaternions: np.ndarray) -> np.ndarray:
    """(N, 9) row-major rotation matrices of quaternions (N, 4) in MuJoCo's (w, x, y, z)
    order, normalized first (MuJoCo's ``mju_quat2Mat``, over a batch)."""
    q = np.asarray(quaternions, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=1,
    )  # fmt: skip


class AntMaze(RowSteps):
    """A batch of ant maze episodes, a :class:`~startcurriculum.envs.base.VectorTask`.

    Parameters
    ----------
    layout:
        ``None`` (the paper's U-maze), a :class:`MazeLayout`, or an ASCII layout file; each
        ``#`` is a 3 × 3 block, ``G`` the goal, ``S`` the default start.
    horizon:
        Episode length T (paper: 2000).
    seed:
        Seed of the reset noise's generator (joint angles and velocities).
    threads:
        Worker threads of the rollout pool; 1 steps on the calling thread.
    fall_terminates:
        End an episode as a failure when the torso's height leaves ``healthy_z``.
    integrator:
        ``"rk4"`` (the ant file's), or ``"euler"`` / ``"implicitfast"`` (faster, other
        dynamics).
    """

    #: rllab ends every path at the horizon and bootstraps with 0 there (as in the point maze)
    horizon_is_terminal = True
    control_range = CONTROL_RANGE
    #: RC's walks run the dynamics from their seed, as in the point maze (a velocity reset
    #: before every walk step would leave an ant standing where it was put)
    walk_resets_state = False

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 2000,
        seed: int = 0,
        threads: int = 1,
        fall_terminates: bool = True,
        healthy_z: tuple[float, float] = HEALTHY_Z,
        integrator: str = "rk4",
    ):
        require_mujoco()
        self.horizon = positive("horizon", horizon, int)
        self.threads = positive("threads", threads, int)
        self.fall_terminates = bool(fall_terminates)
        low_z, high_z = (float(z) for z in healthy_z)
        if not 0 <= low_z < high_z:
            raise UserError(f"healthy_z must be (low, high) with 0 <= low < high, got {healthy_z}")
        self.healthy_z = (low_z, high_z)
        self.rng = np.random.default_rng(seed)
        if layout is None:
            layout = U_MAZE
        elif not isinstance(layout, MazeLayout):
            layout = load_layout(layout)
        self.layout = layout.require_no_holes("the ant maze")
        nx, ny = layout.shape
        self._block_centres = BLOCK_SIZE * np.argwhere(~layout.free).astype(np.float64)
        self._goal = BLOCK_SIZE * np.asarray(layout.goal, dtype=np.float64)
        low = np.full(2, -BLOCK_SIZE / 2)
        high = BLOCK_SIZE * np.array([nx, ny], dtype=np.float64) - BLOCK_SIZE / 2
        around = np.round((self._goal - low) / CELL_SIZE).astype(np.int64)
        initial = np.array([[around[0] + dx, around[1] + dy] for dx in (-1, 0) for dy in (-1, 0)])
        self.start_space = BoxStartSpace(
            low=low,
            high=high,
            feasible=self.is_feasible,
            cell_size=CELL_SIZE,
            goal=self._goal,
            initial_cells=initial,
        )
        self.model = build_model(layout, integrator)
        self.integrator = integrator
        self._sim = BatchedRollout(self.model, SUBSTEPS, self.threads)
        self._qpos, self._qvel = self._sim.qpos, self._sim.qvel
        self._rest = np.asarray(self.model.qpos0, dtype=np.float64).copy()
        obs_low = np.full(OBS_DIM, -np.inf, dtype=np.float32)
        obs_high = np.full(OBS_DIM, np.inf, dtype=np.float32)
        obs_low[29:38], obs_high[29:38] = -1.0, 1.0
        self.observation_space = gym.spaces.Box(obs_low, obs_high, dtype=np.float32)
        # Torques / 150; a Gaussian policy's raw output outside the box is clipped to it.
        self.action_space = gym.spaces.Box(
            -CONTROL_RANGE, CONTROL_RANGE, shape=(self.model.nu,), dtype=np.float32
        )

    def close(self) -> None:
        """Stop the rollout pool's threads (also done when the task is collected)."""
        self._sim.close()

    def seed(self, seed: int | list[int] | None) -> None:
        """Restart the reset noise's generator from ``seed`` (``train`` calls it with a stream
        of the run's seed, so every run and its evaluation get their own noise)."""
        self.rng = np.random.default_rng(seed)

    # -- geometry -------------------------------------------------------------------------
    def is_feasible(self, states: np.ndarray) -> np.ndarray:
        """True where (x, y) keeps at least 2.25 per axis from every block centre."""
        return chebyshev_clear(states, self._block_centres, START_MARGIN)

    # -- state ----------------------------------------------------------------------------
    @property
    def default_start(self) -> np.ndarray | None:
        """The layout's ``S`` block, (3, 3) in the U-maze; None without one."""
        start = self.layout.start
        return None if start is None else BLOCK_SIZE * np.asarray(start, dtype=np.float64)

    @property
    def num_envs(self) -> int:
        return self._sim.num_envs

    @property
    def controllable(self) -> np.ndarray:
        """s̄ of every episode: the torso's (x, y), shape (n, 2), a copy."""
        q = self._qpos
        return self._sim.state[:, q : q + 2].copy()

    @property
    def qpos(self) -> np.ndarray:
        """(n, 15) joint positions of every episode, a copy."""
        return self._sim.state[:, self._qpos : self._qpos + self.model.nq].copy()

    def _checked(self, starts: np.ndarray) -> np.ndarray:
        """Starts the task may reset to (see :func:`~.mujoco_maze.checked_positions`)."""
        return checked_positions(
            starts,
            self.start_space,
            self._block_centres,
            BLOCK_SIZE / 2,
            TORSO_RADIUS,
            CONTACT_TOLERANCE,
            START_MARGIN,
            "the ant's torso",
        )

    def _fresh(self, starts: np.ndarray, noise: bool) -> np.ndarray:
        """Full-physics states at the rest pose with the torso at ``starts``, with the reset
        noise drawn from :attr:`rng` when ``noise``."""
        n = starts.shape[0]
        nq, nv = self.model.nq, self.model.nv
        state = np.zeros((n, self._sim.nstate))
        qpos = state[:, self._qpos : self._qpos + nq]
        qpos[:] = self._rest
        qpos[:, :2] = starts
        if noise:
            qpos[:, 7:] += self.rng.uniform(-JOINT_NOISE, JOINT_NOISE, size=(n, nq - 7))
            state[:, self._qvel : self._qvel + nv] = VELOCITY_NOISE * self.rng.standard_normal(
                (n, nv)
            )
        return state

    def _observation(self, states: np.ndarray) -> np.ndarray:
        nq, nv = self.model.nq, self.model.nv
        qpos = states[:, self._qpos : self._qpos + nq]
        obs = np.empty((states.shape[0], OBS_DIM), dtype=np.float32)
        obs[:, :nq] = qpos
        obs[:, nq : nq + nv] = states[:, self._qvel : self._qvel + nv]
        obs[:, 29:38] = np.clip(rotation_matrices(qpos[:, 3:7]), -1.0, 1.0)
        obs[:, 38:41] = qpos[:, :3]  # a free joint's position is its body's frame origin
        return obs

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Begin one episode per row of ``starts`` (N, 2) with the reset noise; (N, 41)."""
        starts = self._checked(starts)
        if starts.shape[0] != self.num_envs:
            self._sim.allocate(starts.shape[0])
        self._sim.state[:] = self._fresh(starts, noise=True)
        return self._observation(self._sim.state)

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Restart the episodes ``index`` from ``starts`` (with the reset noise); their
        observations."""
        starts = self._checked(starts)
        fresh = self._fresh(starts, noise=True)
        self._sim.state[np.asarray(index, dtype=np.int64)] = fresh
        return self._observation(fresh)

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray:
        """s̄ = the torso's (x, y) of observations: their first two entries (float32 there)."""
        return np.asarray(obs, dtype=np.float64)[:, :2].copy()

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Observations with the torso at (N, 2), the rest pose and zero velocity (no noise),
        for probing value functions; a position inside a wall block is a :class:`UserError`."""
        return self._observation(self._fresh(self._checked(states), noise=False))

    # -- dynamics -------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every episode by one step (5 substeps of 0.01) under ``actions`` (N, 8),
        clipped to ±1. Reaching the goal is a success and terminal; a fall (torso height out
        of ``healthy_z``, or a non-finite state) is a failure and terminal."""
        return self._outcome(self._advance_all(actions))

    def _outcome(self, state: np.ndarray) -> StepResult:
        q = self._qpos
        offset = state[:, q : q + 2] - self._goal
        success = np.einsum("ij,ij->i", offset, offset) <= GOAL_TOLERANCE**2
        terminated = success
        if self.fall_terminates:
            z = state[:, q + 2]
            healthy = (z >= self.healthy_z[0]) & (z <= self.healthy_z[1])
            healthy &= np.isfinite(state).all(axis=1)
            terminated = success | ~healthy
        return StepResult(self._observation(state), success.astype(np.float32), terminated, success)


class AntUMazeEnv(TaskEnv):
    """The ant in the U-maze as a Gymnasium environment (``startcurriculum/AntUMaze-v0``).

    ``reset(options={"start": (x, y)})`` puts the torso there (a start inside a wall block, or
    closer than 2.25 per axis to one's centre, is a :class:`UserError`); without a start, at
    S = (3, 3). ``reset(seed=...)`` also reseeds the reset noise, so the same seed gives the
    same first observation. Actions Box(-1, 1, (8,)); episodes end on the goal (terminated,
    ``info["is_success"]``), on a fall (terminated, no success) or after ``horizon`` steps
    (truncated).
    """

    task: AntMaze

    def __init__(
        self,
        layout: str | Path | MazeLayout | None = None,
        horizon: int = 2000,
        fall_terminates: bool = True,
        integrator: str = "rk4",
        render_mode: str | None = None,
    ):
        task = AntMaze(
            layout=layout, horizon=horizon, fall_terminates=fall_terminates, integrator=integrator
        )
        super().__init__(task, render_mode)


@dataclass
class AntMazeSettings:
    """The ant maze's options (a run's ``task_options``) and its baselines' constants."""

    #: this task's defaults for the settings of components (docs/paper-settings.md
    #: §7): RC's N_new, N_old, T_B and M for the ant, the same as the point mass's
    component_defaults: ClassVar[dict[str, dict[str, object]]] = {
        "rc": {"n_new": 200, "n_old": 100, "walk_steps": 50, "walk_states": 10000},
        "asp-rc": {"n_new": 200, "n_old": 100, "walk_steps": 50, "walk_states": 10000},
    }

    layout: str | None = field(
        default=None,
        metadata={"help": "ASCII layout file of 3 × 3 blocks (default: the paper's U-maze)"},
    )
    horizon: int = field(default=2000, metadata={"help": "episode length T"})
    noise_seed: int = field(
        default=0,
        metadata={
            "help": "seed of the reset noise (joint angles, velocities) when the task is used "
            "on its own; train seeds it from the run's --seed"
        },
    )
    fall_terminates: bool = field(
        default=True,
        metadata={"help": "a torso height out of [healthy_z_min, healthy_z_max] ends the episode"},
    )
    healthy_z_min: float = field(default=HEALTHY_Z[0], metadata={"help": "lowest healthy torso z"})
    healthy_z_max: float = field(default=HEALTHY_Z[1], metadata={"help": "highest healthy torso z"})
    integrator: str = field(
        default="rk4",
        metadata={"help": "rk4 (the ant file's), euler or implicitfast (faster, other dynamics)"},
    )
    threads: int = field(
        default=1, metadata={"help": "MuJoCo rollout threads per task (1: no pool)"}
    )

    def __post_init__(self) -> None:
        positive("horizon", self.horizon, int)
        check_threads(self.threads)
        if self.integrator not in INTEGRATORS:
            raise UserError(
                f"unknown integrator {self.integrator!r}; valid are: {', '.join(INTEGRATORS)}"
            )
        if not 0 <= self.healthy_z_min < self.healthy_z_max:
            raise UserError("healthy_z_min must be at least 0 and below healthy_z_max")


@register_task(
    "maze-ant",
    AntMazeSettings,
    "the paper's MuJoCo ant in the U-maze (§5.2.6): 8 motors ±1, goal (3, 9), T = 2000",
    # docs/paper-settings.md §4: the ant's learner (batch 80,000: 40 episodes of T = 2000)
    run_defaults={
        "trpo": {"batch_size": 80000, "discount": 0.998, "max_kl": 1e-2, "damping": 1e-3},
    },
)
def make_ant_maze(settings: AntMazeSettings) -> AntMaze:
    return AntMaze(
        layout=settings.layout,
        horizon=settings.horizon,
        seed=settings.noise_seed,
        threads=settings.threads,
        fall_terminates=settings.fall_terminates,
        healthy_z=(settings.healthy_z_min, settings.healthy_z_max),
        integrator=settings.integrator,
    )
