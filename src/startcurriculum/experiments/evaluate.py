"""Where a trained policy succeeds: one run's checkpoint rolled out from many starts.

Training logs one number per evaluation (the success rate under uniform starts). When it
levels off, the question is which starts fail. :func:`evaluate_run` loads the newest intact
checkpoint of a run directory, rolls the policy out ``rollouts`` times from each of the run's
evaluation starts (every free cell of a grid, the fixed subset of a finite set: the same ones
training's grid evaluation uses) and keeps every episode's outcome, with each start's distance
from the goal: the shortest path in cells through free cells where the space has cells, the
straight-line distance in the start space where it has none. Nothing in the run directory is
changed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from startcurriculum.envs.base import GroupsStarts, group_success
from startcurriculum.errors import UserError, warn
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory, atomic_write, read_arrays
from startcurriculum.experiments.train import grid_evaluation_starts
from startcurriculum.spaces import GridStartSpace, grid_distances
from startcurriculum.streams import PER_START, seed_key, stream


@dataclass
class StartEvaluation:
    """Every episode of one evaluation; row i of each array is episode i."""

    #: the checkpoint's training iteration
    iteration: int
    starts: np.ndarray
    success: np.ndarray
    lengths: np.ndarray
    #: each start's distance from the goal (see :attr:`distance_unit`); -1 where no free
    #: path joins its cell to the goal's
    distance: np.ndarray
    #: "cells" (shortest path through free cells) or "state" (straight line in the start space)
    distance_unit: str
    #: episodes from each start (the starts are repeated, each ``per_start`` rows in a row)
    per_start: int = 1
    #: per-cell success rate on the grid (NaN where no episode started), for spaces with cells
    cell_success: np.ndarray | None = None
    #: the grid's free mask and goal cell, for drawing
    free: np.ndarray | None = None
    goal: np.ndarray | None = None
    #: the centre of cell 0 and the cells' sizes in the task's units, for drawing
    cell_origin: np.ndarray | None = None
    cell_size: np.ndarray | None = None
    #: for a task that groups its starts (the key insertion: in the lock, above it), each
    #: group's mask over the episodes (:class:`~startcurriculum.envs.base.GroupsStarts`)
    groups: dict[str, np.ndarray] = field(default_factory=dict)

    def group_success(self) -> dict[str, tuple[int, float]]:
        """Each start group's episodes and success rate (NaN for an empty group)."""
        return group_success(self.groups, self.success)

    @property
    def success_rate(self) -> float:
        return float(self.success.mean()) if self.success.size else float("nan")

    def by_distance(self, bands: int = 8) -> list[tuple[float, float, int, float]]:
        """Success by distance from the goal: ``(low, high, episodes, success rate)`` for up to
        ``bands`` bands of about equal episode counts, each holding low <= d < high (the last
        one d <= high too); starts with no distance (-1) left out. Cell distances keep integer
        edges."""
        if bands < 1:
            raise ValueError(f"bands must be at least 1, got {bands}")
        reachable = self.distance >= 0
        distance = self.distance[reachable]
        success = self.success[reachable]
        if distance.size == 0:
            return []
        method: Literal["lower", "linear"] = "lower" if self.distance_unit == "cells" else "linear"
        quantiles = np.quantile(distance, np.linspace(0.0, 1.0, bands + 1), method=method)
        edges = np.unique(quantiles)
        if edges.size == 1:
            return [(float(edges[0]), float(edges[0]), int(distance.size), float(success.mean()))]
        # band k holds edges[k] <= d < edges[k + 1]; the last band is closed
        band = np.clip(np.searchsorted(edges, distance, side="right") - 1, 0, edges.size - 2)
        rows = []
        for k in range(edges.size - 1):
            inside = band == k
            if inside.any():
                rows.append(
                    (
                        float(edges[k]),
                        float(edges[k + 1]),
                        int(inside.sum()),
                        float(success[inside].mean()),
                    )
                )
        return rows

    def save(self, path: Path | str) -> Path:
        """Write every array to ``path`` (.npz), whole or not at all."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {
            "iteration": np.asarray(self.iteration),
            "starts": self.starts,
            "success": self.success,
            "lengths": self.lengths,
            "distance": self.distance,
            "distance_unit": np.asarray(self.distance_unit),
            "per_start": np.asarray(self.per_start),
        }
        if self.cell_success is not None:
            arrays.update(cell_success=self.cell_success, free=self.free, goal=self.goal)
            if self.cell_origin is not None and self.cell_size is not None:
                arrays.update(cell_origin=self.cell_origin, cell_size=self.cell_size)
        arrays.update({f"group_{name}": members for name, members in self.groups.items()})
        atomic_write(path, lambda handle: np.savez_compressed(handle, **arrays))
        return path


def load_evaluation(path: Path | str) -> StartEvaluation:
    """An evaluation written by :meth:`StartEvaluation.save`, read back; a missing or
    damaged file is one :class:`UserError`."""
    path = Path(path)
    arrays = read_arrays(path, "evaluation")
    needed = ("iteration", "starts", "success", "lengths", "distance", "distance_unit")
    missing = [name for name in needed if name not in arrays]
    if missing:
        raise UserError(f"{path} is not an evaluation: it lacks {', '.join(missing)}")
    prefix = "group_"
    return StartEvaluation(
        iteration=int(arrays["iteration"]),
        starts=arrays["starts"],
        success=arrays["success"].astype(bool),
        lengths=arrays["lengths"],
        distance=arrays["distance"],
        distance_unit=str(arrays["distance_unit"]),
        per_start=int(arrays.get("per_start", 1)),
        cell_success=arrays.get("cell_success"),
        free=arrays.get("free"),
        goal=arrays.get("goal"),
        cell_origin=arrays.get("cell_origin"),
        cell_size=arrays.get("cell_size"),
        groups={
            name[len(prefix) :]: members.astype(bool)
            for name, members in arrays.items()
            if name.startswith(prefix)
        },
    )


def evaluate_run(
    run_dir: Path | str, rollouts: int | None = None, seed: int = 0
) -> StartEvaluation:
    """Roll the run's latest policy out from every evaluation start of its start space
    (``StartSpace.evaluation_starts``: each free cell of a grid, the fixed subset of a finite
    set), ``rollouts`` episodes each (default: the run's ``eval_rollouts``), sampling actions
    as training's evaluation does. A run evaluated under the paper's protocol (a few random
    starts) is evaluated here on the whole set all the same: that is the point. ``seed`` picks
    the draws; the same arguments give the same episodes."""
    import torch

    from startcurriculum.experiments.components import make_env
    from startcurriculum.rl import make_policy, run_episodes

    run = RunDirectory(run_dir)
    if not run.config_path.is_file():
        raise UserError(f"{run.path} is not a run directory (no {run.config_path.name})")
    if rollouts is not None and rollouts < 1:
        raise UserError(f"rollouts must be a positive number of episodes per start, got {rollouts}")
    config = TrainConfig.load(run.config_path)
    checkpoint = run.load_checkpoint(purpose="evaluate")
    if checkpoint is None:
        raise UserError(
            f"{run.path} has no checkpoint ({run.checkpoint_path.name}); git does not keep "
            "them, so a run can be evaluated only where it was trained or copied whole"
        )
    state = checkpoint.state
    iteration = state.get("iteration")
    if not isinstance(iteration, int) or iteration < 0:
        raise UserError(f"{checkpoint.path} names no training iteration (got {iteration!r})")
    if checkpoint.skipped:
        warn(
            f"{run.path}: {'; '.join(checkpoint.skipped)}; evaluating {checkpoint.path.name} "
            f"(iteration {iteration}) instead"
        )
    env = make_env(config)
    threads = torch.get_num_threads()
    try:
        space = env.start_space
        policy = make_policy(env, hidden=config.trpo.hidden)
        try:
            policy.load_state_dict(state["policy"])
        except (KeyError, RuntimeError) as exc:
            raise UserError(
                f"{checkpoint.path} does not hold a policy for this run's task and network "
                f"({type(exc).__name__}: {exc})"
            ) from None
        policy.eval()
        # The starts of training's grid evaluation (a finite set's subset, the points drawn
        # inside continuous cells); the episodes from a stream of their own.
        per_start = config.eval_rollouts if rollouts is None else rollouts
        starts = grid_evaluation_starts(config.seed, space, per_start)
        rng = stream(config.seed, PER_START, iteration, seed)
        reseed = getattr(env, "seed", None)
        if callable(reseed):
            reseed(seed_key(config.seed, PER_START, iteration, seed, 1))
        torch.set_num_threads(1)
        episodes = run_episodes(env, policy, starts, rng)
        groups = (
            {k: np.asarray(v, dtype=bool) for k, v in env.start_groups(starts).items()}
            if isinstance(env, GroupsStarts)
            else {}
        )
    finally:
        torch.set_num_threads(threads)
        close = getattr(env, "close", None)
        if callable(close):
            close()
    starts = np.asarray(starts, dtype=float)
    success = np.asarray(episodes.success, dtype=bool)
    lengths = np.asarray(episodes.lengths, dtype=np.int64)
    cells = space.cells
    if not isinstance(cells, GridStartSpace):
        goal = np.asarray(space.goal_state, dtype=float).reshape(1, -1)
        distance = np.linalg.norm(starts - goal, axis=1)
        return StartEvaluation(
            distance=distance,
            distance_unit="state",
            iteration=iteration,
            starts=starts,
            success=success,
            lengths=lengths,
            per_start=per_start,
            groups=groups,
        )
    index = cells.cell_index(starts)
    inside = index >= 0
    distance = np.where(inside, grid_distances(cells.free, cells.goal).ravel()[index], -1)
    counts = np.bincount(index[inside], minlength=cells.n_cells)
    wins = np.bincount(index[inside], weights=success[inside], minlength=cells.n_cells)
    rate = np.where(counts > 0, wins / np.maximum(counts, 1), np.nan)
    return StartEvaluation(
        distance=distance,
        distance_unit="cells",
        cell_success=cells.to_grid(rate),
        free=np.asarray(cells.free),
        goal=np.asarray(cells.goal),
        cell_origin=np.asarray(cells.origin, dtype=float),
        cell_size=cells.sizes.copy(),
        iteration=iteration,
        starts=starts,
        success=success,
        lengths=lengths,
        per_start=per_start,
        groups=groups,
    )
