"""Starts from a demonstration, moved backwards as the agent succeeds: Backplay (Resnick et al.
2018), Salimans and Chen 2018 ("Learning Montezuma's Revenge from a single demonstration"), and
the reverse phase of RFCL (Tao et al. 2024).

A demonstration is a sequence of states d_0 … d_{L−1} that ends at the goal. The starts are
drawn uniformly from a window of ``window`` consecutive states, d_f … d_{f+w−1}, that begins
next to the goal (f = L − w). Every ``update_every`` iterations the success rate of the
episodes started in the window is compared with ``threshold``; at or above it the window moves
``step`` states back towards d_0 (f ← max(0, f − step)), where it stays once it reaches the
demonstration's first state.

Where the demonstration comes from: a user passes their own (an array of states, or a ``.npy``
file of one with ``--demo-reverse-demo``); without one, a task that knows one gives it
(:class:`~startcurriculum.envs.base.Demonstrating`: the key insertion's insertion path), and
else a start space with cells (the grid mazes, the continuous and the MuJoCo point maze) gives
the shortest path through free cells from its farthest free cell to the goal, as cell centres
(:func:`shortest_path_demo`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.baselines.base import BASELINES, check_fraction, check_integer, match_states
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.errors import UserError
from startcurriculum.registry import BuildContext
from startcurriculum.spaces import StartSpace, grid_distances


def shortest_path_demo(space: StartSpace) -> np.ndarray:
    """A demonstration on a space with cells: the cell centres of a shortest path through
    face-adjacent free cells from the free cell farthest from the goal (the first in flat
    order among the farthest) to the goal cell, that cell first. Each step goes to the first
    neighbour, in axis order, one move nearer the goal."""
    cells = space.cells
    if cells is None:
        raise UserError(
            f"demo-reverse needs a demonstration: {type(space).__name__} has no cells to find "
            "a path through; pass one as an array of states (a .npy file: --demo-reverse-demo)"
        )
    distance = grid_distances(cells.free, cells.goal)
    shape = np.asarray(distance.shape)
    # the face moves in axis order: −1 then +1 along each axis
    moves = np.concatenate(
        [-np.eye(shape.size, dtype=np.int64), np.eye(shape.size, dtype=np.int64)]
    )
    moves = moves.reshape(2, shape.size, shape.size).transpose(1, 0, 2).reshape(-1, shape.size)
    here = np.array(np.unravel_index(int(np.argmax(distance)), distance.shape))
    path = [here]
    while distance[tuple(here)] > 0:
        ahead = here + moves
        inside = np.all((ahead >= 0) & (ahead < shape), axis=1)
        nearer = np.zeros(len(moves), dtype=bool)
        nearer[inside] = distance[tuple(ahead[inside].T)] == distance[tuple(here)] - 1
        here = ahead[int(np.argmax(nearer))]  # the first move one step nearer the goal
        path.append(here)
    flat = np.ravel_multi_index(tuple(np.array(path).T), distance.shape)
    return np.asarray(cells.cell_center(flat), dtype=float)


class DemoReverse:
    """Reverse curriculum along a demonstration (see :mod:`startcurriculum.baselines.demo_reverse`).

    ``demo`` (L, d) runs from its first state to the goal; None takes
    :func:`shortest_path_demo` of the space. Every state of it must be a feasible start.
    Episodes whose start is not a state of the current window (none, unless a caller mixes
    other starts in) do not count towards its success rate."""

    def __init__(
        self,
        space: StartSpace,
        demo: np.ndarray | None = None,
        update_every: int = 5,
        window: int = 10,
        step: int = 5,
        threshold: float = 0.5,
    ):
        self.update_every = check_integer("update_every (l)", update_every, 1)
        DemoReverseSettings(window, step, threshold)  # the checks, one place
        self.space = space
        states = shortest_path_demo(space) if demo is None else np.asarray(demo, dtype=float)
        if states.ndim != 2 or states.shape[1] != space.dim or states.shape[0] == 0:
            raise UserError(
                f"a demonstration is an array of states (L, {space.dim}); got shape "
                f"{tuple(states.shape)}"
            )
        if not np.all(np.isfinite(states)) or not space.is_feasible(states).all():
            first = int(
                np.flatnonzero(~(space.is_feasible(states) & np.isfinite(states).all(1)))[0]
            )
            raise UserError(f"the demonstration's state {first} is not a feasible start")
        self.demo = states
        self.window = int(window)
        self.step = int(step)
        self.threshold = float(threshold)
        self.far = max(0, states.shape[0] - self.window)  # f: the window's first state
        self.extra_steps = 0
        self.iteration = 0
        self.updates = 0
        self.last_success = math.nan
        self._pending_success: list[np.ndarray] = []

    def window_states(self) -> np.ndarray:
        """The states the starts are drawn from now, d_f … d_{f+w−1}."""
        return self.demo[self.far : self.far + self.window]

    # -- the seam ---------------------------------------------------------------------------
    def begin(self) -> None:
        """Nothing to prepare: the first window is the one next to the goal."""

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n starts uniform with replacement over the window's states (copies)."""
        states = self.window_states()
        return states[rng.integers(states.shape[0], size=n)].copy()

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Record which episodes from the window succeeded; every ``update_every`` iterations
        (an update: True) move the window back when their success rate reaches
        ``threshold``."""
        starts = np.asarray(batch.starts, dtype=float).reshape(-1, self.space.dim)
        states = self.window_states()
        from_window = match_states(starts, states, self.space) >= 0
        self._pending_success.append(np.asarray(batch.success, dtype=bool)[from_window])
        self.iteration += 1
        if self.iteration % self.update_every:
            return False
        outcomes = np.concatenate([np.zeros(0, dtype=bool), *self._pending_success])
        self._pending_success = []
        # an update every l iterations, as the PM curricula's, whether or not the window moves
        self.updates += 1
        if outcomes.size:
            self.last_success = float(outcomes.mean())
            if self.last_success >= self.threshold:
                self.far = max(0, self.far - self.step)
        return True

    # -- reporting --------------------------------------------------------------------------
    def stats(self) -> dict[str, float]:
        """``demo_back`` (how far back the window's first state lies, as a share of the
        demonstration: 0 next to the goal, 1 at its first state), ``demo_success`` (success
        from the window at the last update; NaN before it)."""
        span = max(1, self.demo.shape[0] - self.window)
        back = (max(0, self.demo.shape[0] - self.window) - self.far) / span
        return {"demo_back": float(back), "demo_success": float(self.last_success)}

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "far": self.far,
            "last_success": self.last_success,
            "pending_success": [s.copy() for s in self._pending_success],
            "demo": self.demo.copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        demo = np.array(state["demo"], dtype=float).reshape(-1, self.space.dim)
        if demo.shape != self.demo.shape or not np.array_equal(demo, self.demo):
            raise UserError("the checkpoint's demonstration differs from this run's")
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.far = int(state["far"])
        self.last_success = float(state["last_success"])
        self._pending_success = [np.array(s, dtype=bool) for s in state["pending_success"]]


@dataclass
class DemoReverseSettings:
    """The window, its step and the success threshold that moves it (the demonstration
    itself, a file, is read by the factory)."""

    window: int = field(default=10, metadata={"help": "demo-reverse: states the starts come from"})
    step: int = field(default=5, metadata={"help": "demo-reverse: states the window moves back"})
    threshold: float = field(
        default=0.5, metadata={"help": "demo-reverse: success from the window that moves it"}
    )
    demo: str = field(
        default="",
        metadata={
            "help": "demo-reverse: a .npy file of the demonstration's states (L, d), first to "
            "goal (default: the shortest path from the farthest free cell)"
        },
    )

    def __post_init__(self) -> None:
        check_integer("window", self.window, 1)
        check_integer("step", self.step, 1)
        check_fraction("threshold", self.threshold, open_below=True)


def load_demo(path: str) -> np.ndarray:
    """The states of a ``.npy`` demonstration file, or one clear error."""
    try:
        return np.asarray(np.load(Path(path), allow_pickle=False), dtype=float)
    except (OSError, ValueError) as exc:
        raise UserError(f"cannot read the demonstration {path!r}: {exc}") from None


@BASELINES.register(
    "demo-reverse",
    DemoReverseSettings,
    "reverse curriculum along a demonstration (Backplay, Resnick et al. 2018)",
    label=lambda settings: "Demo reverse",
)
def _demo_reverse(settings: DemoReverseSettings, context: BuildContext) -> DemoReverse:
    from startcurriculum.envs.base import Demonstrating

    # the user's file first, then the task's own demonstration, then a space's shortest path
    demo = load_demo(settings.demo) if settings.demo else None
    if demo is None and isinstance(context.env, Demonstrating):
        demo = np.asarray(context.env.demonstration(), dtype=float)
    return DemoReverse(
        context.space,
        demo,
        update_every=context.update_every,
        window=settings.window,
        step=settings.step,
        threshold=settings.threshold,
    )
