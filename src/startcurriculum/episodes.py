"""Episodes in, starts out: the seam between any training loop and a curriculum.

- :class:`TrajectoryBatch` is what a curriculum observes: whole episodes as flat arrays.
- :class:`StartQueue` hands out starts drawn from a curriculum in chunks, any number at a
  time; :class:`StartQueues` keeps one queue per sub-environment, so that sub-envs that reset
  on their own (a Gymnasium vector env with autoreset) each take their next start from the
  curriculum.
- :class:`EpisodeRecorder` collects s̄ step by step per sub-env and the outcome of each finished
  episode, and builds the :class:`~startcurriculum.types.TrajectoryBatch` a curriculum
  observes, checked by :func:`check_batch`.

The built-in training loop takes its starts from a :class:`StartQueue` and checks its batches
with :func:`check_batch` too. Numpy only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from startcurriculum.errors import UserError
from startcurriculum.spaces import StartSpace


@dataclass(frozen=True)
class TrajectoryBatch:
    """Whole episodes, flattened so that every model update is a few vectorized numpy calls.

    ``states`` holds the controllable start sub-space coordinates s̄ of every state s_0 … s_{T-1}
    of every episode (not the terminal state), concatenated episode after episode;
    ``episode[k]`` is the episode of ``states[k]``.
    """

    states: np.ndarray  # (N, d) float: s̄ of every non-terminal state
    episode: np.ndarray  # (N,) int: episode index of each state, in 0 .. E-1
    success: np.ndarray  # (E,) bool: the episode reached the goal
    lengths: np.ndarray  # (E,) int: steps of each episode
    starts: np.ndarray  # (E, d) float: s̄ of each episode's start
    #: (N,) float: the learner's advantage estimate of each state (the built-in TRPO's GAE,
    #: before normalisation), where the learner hands one over; None otherwise
    advantages: np.ndarray | None = None

    @property
    def num_episodes(self) -> int:
        return int(self.success.shape[0])

    @property
    def num_steps(self) -> int:
        return int(self.lengths.sum())

    @property
    def success_rate(self) -> float:
        return float(self.success.mean()) if self.success.size else 0.0

    @staticmethod
    def concatenate(batches: list[TrajectoryBatch]) -> TrajectoryBatch:
        """Join batches, renumbering episodes."""
        offsets = np.cumsum([0] + [b.num_episodes for b in batches[:-1]])
        return TrajectoryBatch(
            states=np.concatenate([b.states for b in batches]),
            episode=np.concatenate([b.episode + o for b, o in zip(batches, offsets, strict=True)]),
            success=np.concatenate([b.success for b in batches]),
            lengths=np.concatenate([b.lengths for b in batches]),
            starts=np.concatenate([b.starts for b in batches]),
            advantages=(
                np.concatenate([b.advantages for b in batches])
                if batches and all(b.advantages is not None for b in batches)
                else None
            ),
        )


@dataclass(frozen=True)
class StartDistribution:
    """A snapshot of a start distribution that another process can sample from: plain arrays,
    picklable, no model inside.

    ``kind`` is ``"cells"`` (``probabilities`` over the flat cells of the space's grid; a
    start is drawn in a cell as :meth:`GridStartSpace.sample_in_cells` does), ``"states"``
    (``probabilities`` over the rows of ``states``), ``"initial"`` (the space's initial
    starts) or ``"uniform"`` (uniform over the space's feasible starts: the comparison a
    curriculum has to beat). With ``uniform_share`` ε > 0 each start is drawn uniformly over
    the feasible starts with probability ε instead (a curriculum's uniform share before it
    has a distribution of its own; see :class:`~startcurriculum.StartCurriculum`). The
    sampling process brings its own copy of the start space.
    """

    kind: str
    probabilities: np.ndarray | None = None
    states: np.ndarray | None = None
    uniform_share: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("cells", "states", "initial", "uniform"):
            raise ValueError(f"kind must be cells, states, initial or uniform, got {self.kind!r}")
        share = self.uniform_share
        if isinstance(share, bool) or not isinstance(share, int | float) or not 0 <= share <= 1:
            raise ValueError(
                f"uniform_share must be a number in [0, 1] (a curriculum's current share), "
                f"got {share!r}"
            )
        if self.kind not in ("initial", "uniform"):
            p = np.asarray(self.probabilities, dtype=float).reshape(-1)
            if p.size == 0 or np.any(p < 0) or not np.isclose(p.sum(), 1.0):
                raise ValueError("probabilities must be non-negative and sum to 1")
            if self.kind == "states" and (
                self.states is None or np.asarray(self.states).shape[0] != p.size
            ):
                raise ValueError("a distribution over states needs one probability per state")

    def sample(self, n: int, space: StartSpace, rng: np.random.Generator) -> np.ndarray:
        """n starts (n, d) drawn in ``space``."""
        starts = self._draw(n, space, rng)
        if self.uniform_share > 0.0:
            return mix_uniform(starts, self.uniform_share, space, rng)
        return starts

    def _draw(self, n: int, space: StartSpace, rng: np.random.Generator) -> np.ndarray:
        """n starts from ``kind`` alone, before any uniform share."""
        if self.kind == "initial":
            return space.sample_initial(n, rng)
        if self.kind == "uniform":
            return space.sample_uniform(n, rng)
        p = np.asarray(self.probabilities, dtype=float).reshape(-1)
        picks = rng.choice(p.size, size=n, p=p)
        if self.kind == "states":
            return np.asarray(self.states, dtype=float)[picks].copy()
        grid = space.cells
        if grid is None or grid.n_cells != p.size:
            raise UserError(
                f"a distribution over {p.size} cells does not fit this start space "
                f"({'no cells' if grid is None else f'{grid.n_cells} cells'})"
            )
        return grid.sample_in_cells(picks, rng)


def mix_uniform(
    starts: np.ndarray, share: float, space: StartSpace, rng: np.random.Generator
) -> np.ndarray:
    """``starts`` (n, d) with each row replaced, with probability ``share``, by a uniform
    draw over the feasible starts of ``space`` (the rows kept are left as they are)."""
    swap = np.less(rng.random(starts.shape[0]), share)
    if swap.any():
        starts = starts.copy()
        starts[swap] = space.sample_uniform(int(swap.sum()), rng)
    return starts


#: draws n starts (n, d) from the current start distribution
SampleFn = Callable[[int], np.ndarray]


class StartQueue:
    """Starts drawn ``chunk`` at a time from ``sample`` and handed out in order.

    :meth:`take` returns the next n starts, drawing a new chunk whenever fewer than n are
    left (so the draws, and the random numbers they use, do not depend on how the starts are
    split between calls). :meth:`clear` drops the pre-drawn starts, e.g. after the curriculum
    changed its distribution.
    """

    def __init__(self, sample: SampleFn, chunk: int):
        if chunk <= 0:
            raise ValueError(f"chunk must be positive, got {chunk}")
        self.sample = sample
        self.chunk = int(chunk)
        self._queue: np.ndarray | None = None
        self._pos = 0

    def _draw(self) -> np.ndarray:
        starts = np.asarray(self.sample(self.chunk))
        if starts.ndim != 2 or starts.shape[0] != self.chunk:
            raise ValueError(
                f"sample({self.chunk}) must return an array of {self.chunk} starts, "
                f"got shape {starts.shape}"
            )
        return starts

    def __len__(self) -> int:
        return 0 if self._queue is None else self._queue.shape[0] - self._pos

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` starts (n, d)."""
        if self._queue is None:
            self._queue, self._pos = self._draw(), 0
        while self._pos + n > self._queue.shape[0]:
            self._queue = np.concatenate([self._queue[self._pos :], self._draw()])
            self._pos = 0
        out = self._queue[self._pos : self._pos + n]
        self._pos += n
        return out

    def clear(self) -> None:
        self._queue, self._pos = None, 0


class StartQueues:
    """One :class:`StartQueue` per sub-environment: ``next(i)`` is sub-env i's next start."""

    def __init__(self, sample: SampleFn, num_envs: int, chunk: int = 1):
        if num_envs <= 0:
            raise ValueError(f"num_envs must be positive, got {num_envs}")
        self.queues = [StartQueue(sample, chunk) for _ in range(int(num_envs))]

    def next(self, env_index: int) -> np.ndarray:
        return self.queues[env_index].take(1)[0]

    def clear(self) -> None:
        for queue in self.queues:
            queue.clear()


def check_batch(batch: TrajectoryBatch, space: StartSpace | None = None) -> TrajectoryBatch:
    """``batch`` if its arrays are consistent (and its states inside ``space``), else a
    :class:`UserError` naming the first problem. Nothing is dropped or repaired."""
    states, episode = np.asarray(batch.states), np.asarray(batch.episode)
    success, lengths, starts = (
        np.asarray(batch.success),
        np.asarray(batch.lengths),
        np.asarray(batch.starts),
    )
    if states.ndim != 2 or not np.issubdtype(states.dtype, np.floating):
        raise UserError(f"states must be a float (N, d) array, got {states.dtype} {states.shape}")
    n, d = states.shape
    if space is not None and d != space.dim:
        raise UserError(f"states have {d} coordinates, the start space {space.dim}")
    if not np.isfinite(states).all():
        raise UserError("states contain NaN or infinite values")
    if success.ndim != 1 or success.dtype != np.bool_:
        raise UserError(f"success must be a bool (E,) array, got {success.dtype} {success.shape}")
    e = success.shape[0]
    for name, array in (("episode", episode), ("lengths", lengths)):
        if not np.issubdtype(array.dtype, np.integer):
            raise UserError(f"{name} must hold integers, got {array.dtype}")
    if lengths.shape != (e,):
        raise UserError(f"lengths must have one entry per episode ({e}), got {lengths.shape}")
    if e and lengths.min() <= 0:
        raise UserError("every episode needs at least one step (a length of 0 was given)")
    if int(lengths.sum()) != n:
        raise UserError(f"episode lengths add up to {int(lengths.sum())} steps, states hold {n}")
    if episode.shape != (n,) or not np.array_equal(episode, np.repeat(np.arange(e), lengths)):
        raise UserError("episode must number the states 0,0,..,1,1,.. in order of lengths")
    if starts.shape != (e, d):
        raise UserError(f"starts must be an (E, d) = ({e}, {d}) array, got {starts.shape}")
    offsets = np.cumsum(lengths) - lengths
    if e and not np.array_equal(starts, states[offsets]):
        raise UserError("each episode's start must be its first state")
    if batch.advantages is not None:
        advantages = np.asarray(batch.advantages)
        if advantages.shape != (n,):
            raise UserError(f"advantages must be one per state ({n},), got {advantages.shape}")
        if not np.isfinite(advantages).all():
            bad = int((~np.isfinite(advantages)).sum())
            raise UserError(f"advantages must be finite, {bad} of {n} are not (NaN or ±inf)")
    if space is not None and n:
        inside = space.contains(states)
        if not inside.all():
            bad = states[~inside][0]
            raise UserError(f"state {tuple(bad.tolist())} lies outside the start space's bounds")
    return batch


def _real_array(value: object, what: str) -> np.ndarray:
    """``value`` as a float array, or a :class:`UserError` for text, objects or complex
    numbers (which numpy would reject with its own error, or silently cut to their real part)."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf":
        raise UserError(f"{what} must hold real numbers, got an array of {array.dtype}")
    return array.astype(float)


def batch_of_episodes(
    states: list[np.ndarray], success: list[bool], space: StartSpace
) -> TrajectoryBatch:
    """Episodes given as one (T_e, d) array of s̄ per episode and one outcome each, as a
    checked :class:`TrajectoryBatch` (episodes numbered in list order)."""
    d = space.dim
    parts = [np.asarray(p, dtype=float).reshape(-1, d) for p in states]
    lengths = np.array([p.shape[0] for p in parts], dtype=np.int64)
    flat = np.concatenate(parts) if parts else np.zeros((0, d))
    offsets = np.cumsum(lengths) - lengths
    batch = TrajectoryBatch(
        states=flat,
        episode=np.repeat(np.arange(lengths.shape[0], dtype=np.int64), lengths),
        success=np.array(success, dtype=bool).reshape(-1),
        lengths=lengths,
        starts=flat[offsets] if parts else np.zeros((0, d)),
    )
    return check_batch(batch, space)


class EpisodeRecorder:
    """Builds a :class:`TrajectoryBatch` from per-step s̄ and per-episode outcomes.

    For each sub-env ``i``: :meth:`step` with s̄ of the state each step *starts from* (s_0 …
    s_{T-1}, never the terminal state), then :meth:`end` with whether the episode succeeded.
    :meth:`batch` returns the episodes finished since the last call, in the order they ended,
    and forgets them. Mistakes (a wrong shape, a state outside the space, an episode ended
    without a step) raise a :class:`UserError` at once.
    """

    def __init__(self, space: StartSpace, num_envs: int):
        if num_envs <= 0:
            raise ValueError(f"num_envs must be positive, got {num_envs}")
        self.space = space
        self.num_envs = int(num_envs)
        self._open: list[list[np.ndarray]] = [[] for _ in range(self.num_envs)]
        self._done_states: list[np.ndarray] = []
        self._done_success: list[bool] = []

    def _env(self, env_index: int) -> int:
        if not 0 <= int(env_index) < self.num_envs:
            raise UserError(f"sub-env index {env_index} is outside 0 .. {self.num_envs - 1}")
        return int(env_index)

    def step(self, env_index: int, state: np.ndarray) -> None:
        """Record s̄ of the state sub-env ``env_index`` steps from."""
        i = self._env(env_index)
        state = _real_array(state, "a state").reshape(-1)
        if state.shape[0] != self.space.dim or not np.isfinite(state).all():
            raise UserError(
                f"a state needs {self.space.dim} finite coordinates, got {state.tolist()}"
            )
        if not self.space.contains(state[None])[0]:
            raise UserError(f"state {tuple(state.tolist())} lies outside the start space's bounds")
        self._open[i].append(state)

    def step_all(self, states: np.ndarray) -> None:
        """Record one state per sub-env, (num_envs, d)."""
        states = _real_array(states, "step_all's states")
        if states.shape != (self.num_envs, self.space.dim):
            raise UserError(
                f"step_all needs ({self.num_envs}, {self.space.dim}) states, got {states.shape}"
            )
        for i in range(self.num_envs):
            self.step(i, states[i])

    def end(self, env_index: int, success: bool) -> None:
        """Close sub-env ``env_index``'s episode with its outcome."""
        i = self._env(env_index)
        if not self._open[i]:
            raise UserError(f"sub-env {i} ended an episode with no recorded step")
        self._done_states.append(np.stack(self._open[i]))
        self._done_success.append(bool(success))
        self._open[i] = []

    def discard(self, env_index: int) -> None:
        """Drop sub-env ``env_index``'s unfinished episode (e.g. a reset before its end)."""
        self._open[self._env(env_index)] = []

    @property
    def finished(self) -> int:
        return len(self._done_success)

    def batch(self) -> TrajectoryBatch:
        """The finished episodes as a checked batch; they are then forgotten."""
        batch = batch_of_episodes(self._done_states, self._done_success, self.space)
        self._done_states, self._done_success = [], []
        return batch
