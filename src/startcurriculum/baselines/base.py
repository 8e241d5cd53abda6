"""The seam every start generator plugs into: "starts for the next batch; here are the
trajectories that came back"."""

from __future__ import annotations

import math
import numbers
from typing import Any, Protocol, runtime_checkable

import numpy as np

from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.registry import Registry
from startcurriculum.spaces import StartSpace

#: the start generators that are not a PM model plus a selector, by name (``--curriculum``);
#: their options in ``baseline_options`` (a task's own constants fill the defaults, e.g. the
#: point maze's RC N_new = 200); factories ``(settings, BuildContext) -> StartGenerator``
BASELINES: Registry[StartGenerator] = Registry("baseline", "baseline_options")


@runtime_checkable
class StartGenerator(Protocol):
    """What the training loop needs from a curriculum or a baseline.

    :class:`~startcurriculum.StartCurriculum` is one; the baselines (RC, SAGG-RIAC, ...) are
    others. The loop calls :meth:`begin` once, then each iteration :meth:`sample` for the
    starts of the batch's episodes and :meth:`observe` with the finished episodes (whose
    ``starts`` are exactly the states :meth:`sample` returned). ``extra_steps`` counts
    environment steps the generator spent outside training (RC's random walks), which the
    loop reports separately from training steps.
    """

    # Read-only members: an attribute or a property (StartCurriculum's extra_steps) will do.
    @property
    def space(self) -> StartSpace: ...

    @property
    def updates(self) -> int:
        """Updates of the start distribution so far."""
        ...

    @property
    def extra_steps(self) -> int:
        """Environment steps spent outside training (0 for the PM-based curricula)."""
        ...

    def begin(self) -> None: ...

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n feasible start states (n, d)."""
        ...

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Learn from one iteration's episodes; True when the start distribution changed."""
        ...

    def stats(self) -> dict[str, float]:
        """A few numbers for the metrics table (same keys on every call)."""
        ...

    def state_dict(self) -> dict[str, object]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


@runtime_checkable
class SelfPlaying(Protocol):
    """A generator that may hand the loop the learner's batch itself (asymmetric self-play):
    before each iteration's collection the loop asks :meth:`self_play`, and trains on the
    rollout it returns (episodes with their own rewards) instead of task episodes."""

    def self_play(self, iteration: int, policy: Any, rng: np.random.Generator) -> Any:
        """The learner's :class:`~startcurriculum.rl.rollout.Rollout` for iteration
        ``iteration``, or None to train on the task's episodes as usual."""
        ...


@runtime_checkable
class DrawsStartMap(Protocol):
    """A generator that knows its own J and start distribution over the space (the
    :class:`~startcurriculum.StartCurriculum`). Others' maps are estimated from draws."""

    def start_map(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """The arrays of a map snapshot: on a space with cells ``performance`` (J) and
        ``probabilities`` (the start distribution) over its grid; on one without, the
        ``candidates`` states with their ``performance`` and ``probabilities``. ``rng`` is
        for estimates that need draws (none may be needed)."""
        ...


def check_integer(name: str, value: object, minimum: int) -> int:
    """``value`` as an int ≥ ``minimum``, else a ValueError naming the setting (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        bound = "positive" if minimum == 1 else f"at least {minimum}"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return int(value)


def check_fraction(name: str, value: object, open_below: bool = False) -> float:
    """``value`` as a float in [0, 1] (in (0, 1] with ``open_below``), else a ValueError
    naming the setting and the valid range (bools and text refused)."""
    number = math.nan
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        number = float(value)
    if not ((number > 0.0 if open_below else number >= 0.0) and number <= 1.0):
        bounds = "(0, 1]" if open_below else "[0, 1]"
        raise ValueError(f"{name} must be in {bounds}, got {value!r}")
    return number


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``, else a ValueError listing them."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


#: a recorded start is one of a generator's own states when this close, relative to the
#: space's extent: the Gymnasium wrapper records starts from float32 observations
MATCH_TOLERANCE = 1e-5


def match_states(queries: np.ndarray, states: np.ndarray, space: StartSpace) -> np.ndarray:
    """For each query, the index of the state it is (within ``MATCH_TOLERANCE`` of the space's
    largest finite extent, in every coordinate), or -1 where it is none of them."""
    extent = np.asarray(space.high, dtype=float) - np.asarray(space.low, dtype=float)
    finite = extent[np.isfinite(extent)]
    tolerance = MATCH_TOLERANCE * (float(finite.max()) if finite.size else 1.0)
    queries = np.asarray(queries, dtype=float).reshape(-1, space.dim)
    found = np.full(queries.shape[0], -1, dtype=np.int64)
    if states.shape[0] == 0:
        return found
    for begin in range(0, queries.shape[0], 1024):
        part = queries[begin : begin + 1024]
        gaps = np.abs(part[:, None, :] - states[None, :, :]).max(axis=2)
        nearest = np.argmin(gaps, axis=1)
        close = gaps[np.arange(part.shape[0]), nearest] <= tolerance
        found[begin : begin + 1024] = np.where(close, nearest, -1)
    return found
