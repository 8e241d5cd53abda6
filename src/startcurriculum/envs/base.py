"""The task protocol: a batch of episodes stepped at once, with the outcome of each kept honest.

A task steps many episodes together (one numpy call per step, not one Python call per
episode). Each step says, per episode, whether it **terminated** (the episode ends here) and
whether it was a **success** (the goal was reached); the third outcome, **truncation** at the
time limit ``horizon``, is decided by whoever runs the episodes. A termination that is not a
success is a failure (an ant that falls over, a key that leaves its sphere). Learners bootstrap
the critic on truncation and not on termination, unless ``horizon_is_terminal`` says that the
time limit is part of the task itself (the paper's mazes: a finite-horizon problem whose value
at step T is 0).

The Gymnasium face of any task is :class:`TaskEnv`: one episode at a time, the start set with
``reset(options={"start": s̄})``, success in ``info["is_success"]`` (and ``info["success"]``).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from startcurriculum.spaces import StartSpace


class StepResult(NamedTuple):
    """One step of every episode of a task."""

    obs: np.ndarray  # (n, obs_dim) float32
    reward: np.ndarray  # (n,) float32
    terminated: np.ndarray  # (n,) bool: the episode ends with this step
    success: np.ndarray  # (n,) bool: the goal was reached with this step


@runtime_checkable
class VectorTask(Protocol):
    """What the training loop, the baselines and :class:`TaskEnv` need from a task.

    ``reset(starts)`` begins ``len(starts)`` episodes from start states s̄ (rows of the start
    space, each checked: an infeasible start is a :class:`~startcurriculum.UserError`) and
    returns their observations; ``reset_some`` restarts some of them; ``step`` advances all.
    ``controllable`` is s̄ of the current state of every episode (the map from a task's full
    state to its start-space coordinates), a fresh float64 array; ``start_coordinates(obs)``
    is the same map from observations (n, obs_dim) → (n, d), for training loops that see only
    observations (a Gymnasium vector env), as exact as the observation's dtype allows.
    """

    # Read-only members: a task may hold them as attributes or properties, and a narrower type
    # (a Box of float32, a FiniteStartSet) still satisfies the protocol.
    @property
    def start_space(self) -> StartSpace: ...

    @property
    def horizon(self) -> int:
        """Episode length T: the runner truncates there."""
        ...

    @property
    def horizon_is_terminal(self) -> bool:
        """True when reaching the horizon ends the task (no bootstrap), as in the paper's
        mazes."""
        ...

    @property
    def walk_resets_state(self) -> bool:
        """RC's Brownian walks restart from s̄ before every walk step (the mazes: velocity
        reset)."""
        ...

    @property
    def observation_space(self) -> gym.spaces.Box: ...

    @property
    def action_space(self) -> gym.spaces.Space: ...

    @property
    def controllable(self) -> np.ndarray: ...

    def reset(self, starts: np.ndarray) -> np.ndarray: ...

    def reset_some(self, index: np.ndarray, starts: np.ndarray) -> np.ndarray: ...

    def step(self, actions: np.ndarray) -> StepResult: ...

    def start_coordinates(self, obs: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class RowStepping(Protocol):
    """A task that can advance some of its episodes alone: ``step_rows(rows, actions)`` steps
    the episodes ``rows`` under ``actions`` (one row each) and leaves the others as they are,
    returning a :class:`StepResult` with one row per stepped episode. Each stepped episode must
    come out exactly as :meth:`VectorTask.step` would have left it, so that a runner may step
    only the episodes still running (rollouts with many finished episodes, evaluation)."""

    def step_rows(self, rows: np.ndarray, actions: np.ndarray) -> StepResult: ...


@runtime_checkable
class GroupsStarts(Protocol):
    """A task whose starts fall into named groups worth reporting apart (the key insertion's
    starts with the key in the lock and above it): ``start_groups(states)`` returns, for each
    group's name (a lowercase identifier), a boolean mask over the rows of ``states`` (N, d).
    Training's evaluation then writes each group's success beside the overall one
    (``success_rate_<name>``)."""

    def start_groups(self, states: np.ndarray) -> dict[str, np.ndarray]: ...


def group_success(
    groups: dict[str, np.ndarray], success: np.ndarray
) -> dict[str, tuple[int, float]]:
    """Each start group's episodes and success rate (NaN for a group no episode is in), from
    its mask over the episodes and their outcomes."""
    out = {}
    for name, members in groups.items():
        chosen = np.asarray(success)[np.asarray(members, dtype=bool)]
        out[name] = (int(chosen.size), float(chosen.mean()) if chosen.size else float("nan"))
    return out


@runtime_checkable
class Demonstrating(Protocol):
    """A task that knows a demonstration of itself: ``demonstration()`` returns states s̄
    (L, d) of the start space from a first state to the goal, each a feasible start. Curricula
    that start from a demonstration (``demo-reverse``) use it when the user gives none."""

    def demonstration(self) -> np.ndarray: ...


def observation_dim(task: VectorTask) -> int:
    return int(task.observation_space.shape[0])


def discrete_actions(task: VectorTask) -> bool:
    return isinstance(task.action_space, gym.spaces.Discrete)


def action_shape(task: VectorTask) -> tuple[int, ...]:
    """() for a discrete task, (action_dim,) for a continuous one."""
    if discrete_actions(task):
        return ()
    shape = task.action_space.shape
    if shape is None:
        raise TypeError(f"{type(task).__name__}.action_space has no shape")
    return tuple(int(n) for n in shape)


def check_task(task: object) -> VectorTask:
    """``task`` if it implements :class:`VectorTask`, else a TypeError naming what it lacks."""
    if not isinstance(task, VectorTask):
        missing = [
            name
            for name in (
                "start_space",
                "horizon",
                "horizon_is_terminal",
                "walk_resets_state",
                "observation_space",
                "action_space",
                "controllable",
                "reset",
                "reset_some",
                "step",
                "start_coordinates",
            )
            if not hasattr(task, name)
        ]
        raise TypeError(f"{type(task).__name__} is not a VectorTask: it lacks {missing}")
    if (
        not isinstance(task.observation_space, gym.spaces.Box)
        or len(task.observation_space.shape) != 1
    ):
        raise TypeError(f"{type(task).__name__}.observation_space must be a 1-D Box")
    if not isinstance(task.action_space, (gym.spaces.Discrete, gym.spaces.Box)):
        raise TypeError(f"{type(task).__name__}.action_space must be Discrete or Box")
    return task


class TaskEnv(gym.Env):
    """Any :class:`VectorTask` as a Gymnasium environment, one episode at a time.

    ``reset(options={"start": s̄})`` starts there (an infeasible start is an error); without a
    start, at the task's ``default_start`` if it has one (a maze layout's ``S``, the point
    maze's far end of the corridor), else uniform over the feasible starts. Episodes end on
    termination (``terminated``) or after ``horizon`` steps (``truncated``);
    ``info["is_success"]`` (the Gymnasium-Robotics and Stable-Baselines3 convention) and
    ``info["success"]`` tell whether the goal was reached. ``reset(seed=...)`` also reseeds a
    task whose dynamics draw random numbers (one with ``seed(seed)``: the ant's reset noise,
    the discrete maze's slip), so the same seed gives the same episode.
    Reach the start space through wrappers with :func:`start_space_of`.
    """

    metadata = {"render_modes": [], "render_fps": 10}

    def __init__(self, task: VectorTask, render_mode: str | None = None):
        self.task = check_task(task)
        self.observation_space = task.observation_space
        self.action_space = task.action_space
        self.render_mode = render_mode
        self._steps = 0

    @property
    def start_space(self) -> StartSpace:
        return self.task.start_space

    def close(self) -> None:
        """Release what the task holds (a MuJoCo task's rollout threads), if it has a
        ``close``."""
        close = getattr(self.task, "close", None)
        if callable(close):
            close()
        super().close()

    def reset(
        self, *, seed: int | None = None, options: dict[str, object] | None = None
    ) -> tuple[np.ndarray, dict[str, object]]:
        super().reset(seed=seed)
        reseed = getattr(self.task, "seed", None)
        if seed is not None and callable(reseed):
            reseed(seed)
        start = (options or {}).get("start")
        space = self.task.start_space
        if start is None:
            start = getattr(self.task, "default_start", None)
        if start is None:
            state = space.sample_uniform(1, self.np_random)[0]
        else:
            state = space.check_start(np.asarray(start, dtype=np.float64))
        self._steps = 0
        obs = self.task.reset(state[None])[0]
        return obs.copy(), {"success": False, "is_success": False}

    def _check_action(self, action: object) -> np.ndarray:
        space = self.action_space
        if isinstance(space, gym.spaces.Discrete):
            if not space.contains(action):
                raise ValueError(f"action must be one of 0 .. {space.n - 1}, got {action}")
            return np.array([action])
        assert isinstance(space, gym.spaces.Box)  # check_task admits Discrete or Box only
        values = np.asarray(action, dtype=np.float64)
        if values.shape != space.shape or not np.isfinite(values).all():
            raise ValueError(f"action must be {space.shape[0]} finite numbers, got {values!r}")
        return values[None]

    def step(self, action: object) -> tuple[np.ndarray, float, bool, bool, dict[str, object]]:
        result = self.task.step(self._check_action(action))
        self._steps += 1
        terminated = bool(result.terminated[0])
        success = bool(result.success[0])
        truncated = not terminated and self._steps >= self.task.horizon
        info: dict[str, object] = {"success": success, "is_success": success}
        return result.obs[0].copy(), float(result.reward[0]), terminated, truncated, info


def start_space_of(env: gym.Env) -> StartSpace:
    """The start space of a package env, through any Gymnasium wrappers."""
    return env.get_wrapper_attr("start_space")
