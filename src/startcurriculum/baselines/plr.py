"""Prioritized level replay over start states (Jiang, Grefenstette, Rocktäschel 2021,
"Prioritized Level Replay", ICML).

A buffer of up to ``buffer_size`` starts seen in training, each with a score S_i (how much the
learner still has to learn from it) and the episode count C_i at which it was last played.
Each start of a batch is a replay with probability ``replay_prob`` (once the buffer holds a
start), drawn from the buffer with

    P_replay(i) = (1 − ρ) · h(S_i)^{1/β} / Σ_j h(S_j)^{1/β} + ρ · (c − C_i) / Σ_j (c − C_j),

h(S_i) = 1 / rank(S_i) (rank 1 the highest score), β the ``temperature``, ρ the ``staleness``
weight and c the episodes played so far; otherwise it is a fresh start, uniform over the
space. After each iteration every episode scores its start: the start's score is replaced by
the latest (the mean over that iteration's episodes from it) and its C_i set to c; a fresh
start enters the buffer while there is room, else in place of the lowest-scored start if its
score is higher. ``P_replay`` is recomputed every ``update_every`` iterations.

**Scores.** With the built-in TRPO, from its GAE Â_t of the episode's steps (the batch's
``advantages``): ``positive-value-loss`` (PLR's default) (1/T) Σ_t max(Â_t, 0), or
``l1-value-loss`` (1/T) Σ_t |Â_t|. A learner that hands over no advantages (SB3 or RLlib
through the Gymnasium wrapper: the callback sees episodes, not the learner's values) gets an
empirical value loss instead: |r − V̂(s)|, r the episode's success (0/1) and V̂(s) the start's
mean success over its episodes so far (for a fresh start, the iteration's mean success).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np

from startcurriculum.baselines.base import (
    BASELINES,
    check_choice,
    check_fraction,
    check_integer,
    match_states,
)
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.registry import BuildContext
from startcurriculum.spaces import StartSpace

SCORES = ("positive-value-loss", "l1-value-loss")


def episode_scores(batch: TrajectoryBatch, score: str) -> np.ndarray:
    """Each episode's score (E,) from the batch's per-step advantages."""
    assert batch.advantages is not None
    advantages = np.asarray(batch.advantages, dtype=float)
    parts = np.maximum(advantages, 0.0) if score == "positive-value-loss" else np.abs(advantages)
    episode = np.asarray(batch.episode, dtype=np.int64)
    totals = np.bincount(episode, weights=parts, minlength=batch.num_episodes)
    return totals / np.maximum(np.asarray(batch.lengths, dtype=float), 1.0)


def rank_weights(scores: np.ndarray, temperature: float) -> np.ndarray:
    """h(S_i)^{1/β} normalised: h = 1 / rank, rank 1 the highest score (ties by position)."""
    order = np.argsort(-scores, kind="stable")
    ranks = np.empty(scores.size)
    ranks[order] = np.arange(1, scores.size + 1)
    weights = (1.0 / ranks) ** (1.0 / temperature)
    return weights / weights.sum()


class PrioritizedReplay:
    """PLR over start states; see :mod:`startcurriculum.baselines.plr`."""

    def __init__(
        self,
        space: StartSpace,
        update_every: int = 5,
        buffer_size: int = 1000,
        replay_prob: float = 0.5,
        temperature: float = 0.1,
        staleness: float = 0.1,
        score: str = "positive-value-loss",
    ):
        self.update_every = check_integer("update_every (l)", update_every, 1)
        PlrSettings(buffer_size, replay_prob, temperature, staleness, score)  # the checks
        self.space = space
        self.buffer_size = int(buffer_size)
        self.replay_prob = float(replay_prob)
        self.temperature = float(temperature)
        self.staleness = float(staleness)
        self.score = score
        self.extra_steps = 0
        self.iteration = 0
        self.updates = 0
        self.episodes = 0  # c
        self.states = np.zeros((0, space.dim))
        self.scores = np.zeros(0)
        self.played = np.zeros(0, dtype=np.int64)  # C_i
        self.outcomes = np.zeros(0)  # Σ success from each start (the empirical value)
        self.visits = np.zeros(0)
        self.probabilities = np.zeros(0)
        self.last_replayed = math.nan

    # -- the seam ---------------------------------------------------------------------------
    def begin(self) -> None:
        """Nothing to prepare: an empty buffer, every start fresh."""

    def replay_probabilities(self) -> np.ndarray:
        """P_replay over the buffer's starts, now."""
        if self.scores.size == 0:
            return np.zeros(0)
        by_score = rank_weights(self.scores, self.temperature)
        age = (self.episodes - self.played).astype(float)
        by_age = age / age.sum() if age.sum() > 0 else np.full(age.size, 1.0 / age.size)
        return (1.0 - self.staleness) * by_score + self.staleness * by_age

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n starts: each a replay from the buffer with probability ``replay_prob`` (by
        ``P_replay`` as of the last update), else fresh and uniform."""
        replays = 0
        if self.probabilities.size:
            replays = int((rng.random(n) < self.replay_prob).sum())
        dim = self.space.dim
        fresh = self.space.sample_uniform(n - replays, rng).astype(float).reshape(-1, dim)
        if replays == 0:
            return fresh
        slots = rng.choice(self.probabilities.size, size=replays, p=self.probabilities)
        starts = np.concatenate([self.states[slots], fresh])
        return starts[rng.permutation(n)]

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Score every episode's start and update the buffer; every ``update_every``
        iterations recompute ``P_replay`` (True)."""
        starts = np.asarray(batch.starts, dtype=float).reshape(-1, self.space.dim)
        success = np.asarray(batch.success, dtype=float)
        if starts.shape[0]:
            slot = self._match(starts)
            if batch.advantages is not None:
                scores = episode_scores(batch, self.score)
            else:
                value = np.full(starts.shape[0], success.mean())  # a fresh start's V̂
                if self.visits.size:
                    mean = self.outcomes / np.maximum(self.visits, 1.0)
                    value = np.where(slot >= 0, mean[np.maximum(slot, 0)], value)
                scores = np.abs(success - value)
            self.last_replayed = float((slot >= 0).mean())
            self._record(starts, slot, scores, success)
        self.iteration += 1
        if self.iteration % self.update_every:
            return False
        self.probabilities = self.replay_probabilities()
        self.updates += 1
        return True

    # -- the buffer -------------------------------------------------------------------------
    def _match(self, starts: np.ndarray) -> np.ndarray:
        """The buffer slot of each start (-1 for a start not in the buffer)."""
        return match_states(starts, self.states, self.space)

    def _record(
        self, starts: np.ndarray, slot: np.ndarray, scores: np.ndarray, success: np.ndarray
    ) -> None:
        """The iteration's results, one start at a time in order of first appearance: a
        buffer start gets the mean score of its episodes; a fresh one enters (or replaces the
        lowest-scored start when it scores higher and the buffer is full)."""
        self.episodes += int(starts.shape[0])
        # group the episodes by start: buffer slot, or the fresh start itself
        seen: dict[bytes, list[int]] = {}
        for k in range(starts.shape[0]):
            key = b"s%d" % slot[k] if slot[k] >= 0 else starts[k].tobytes()
            seen.setdefault(key, []).append(k)
        for members in seen.values():
            index = np.asarray(members)
            score = float(scores[index].mean())
            won = float(success[index].sum())
            if slot[index[0]] >= 0:
                i = int(slot[index[0]])
                self.scores[i] = score
                self.played[i] = self.episodes
                self.outcomes[i] += won
                self.visits[i] += index.size
                continue
            if self.states.shape[0] < self.buffer_size:
                self.states = np.concatenate([self.states, starts[index[0]][None]])
                self.scores = np.append(self.scores, score)
                self.played = np.append(self.played, self.episodes)
                self.outcomes = np.append(self.outcomes, won)
                self.visits = np.append(self.visits, float(index.size))
                continue
            lowest = int(np.argmin(self.scores))
            if score > self.scores[lowest]:
                self.states[lowest] = starts[index[0]]
                self.scores[lowest] = score
                self.played[lowest] = self.episodes
                self.outcomes[lowest] = won
                self.visits[lowest] = float(index.size)

    # -- reporting --------------------------------------------------------------------------
    def stats(self) -> dict[str, float]:
        """``plr_buffer`` (starts held), ``plr_mean_score`` (over them; NaN when empty),
        ``plr_replayed`` (share of the last iteration's episodes from buffer starts)."""
        return {
            "plr_buffer": float(self.scores.size),
            "plr_mean_score": float(self.scores.mean()) if self.scores.size else math.nan,
            "plr_replayed": float(self.last_replayed),
        }

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "episodes": self.episodes,
            "states": self.states.copy(),
            "scores": self.scores.copy(),
            "played": self.played.copy(),
            "outcomes": self.outcomes.copy(),
            "visits": self.visits.copy(),
            "probabilities": self.probabilities.copy(),
            "last_replayed": self.last_replayed,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.episodes = int(state["episodes"])
        self.states = np.array(state["states"], dtype=float).reshape(-1, self.space.dim)
        self.scores = np.array(state["scores"], dtype=float).reshape(-1)
        self.played = np.array(state["played"], dtype=np.int64).reshape(-1)
        self.outcomes = np.array(state["outcomes"], dtype=float).reshape(-1)
        self.visits = np.array(state["visits"], dtype=float).reshape(-1)
        self.probabilities = np.array(state["probabilities"], dtype=float).reshape(-1)
        self.last_replayed = float(state["last_replayed"])


@dataclass
class PlrSettings:
    """PLR's constants (Jiang et al. 2021's defaults: β = 0.1, ρ = 0.1)."""

    buffer_size: int = field(default=1000, metadata={"help": "PLR: starts kept in the buffer"})
    replay_prob: float = field(
        default=0.5, metadata={"help": "PLR: probability that a start is a replay"}
    )
    temperature: float = field(default=0.1, metadata={"help": "PLR: β of the rank prioritisation"})
    staleness: float = field(default=0.1, metadata={"help": "PLR: ρ, the staleness weight"})
    score: str = field(
        default="positive-value-loss",
        metadata={"help": "PLR: score of a start (from the learner's GAE)", "choices": SCORES},
    )

    def __post_init__(self) -> None:
        check_integer("buffer_size", self.buffer_size, 1)
        check_fraction("replay_prob", self.replay_prob)
        check_fraction("staleness", self.staleness)
        given: object = self.temperature
        if isinstance(given, bool) or not isinstance(given, Real) or not float(given) > 0.0:
            raise ValueError(f"temperature must be positive, got {self.temperature!r}")
        check_choice("score", self.score, SCORES)


@BASELINES.register(
    "plr",
    PlrSettings,
    "prioritized level replay (Jiang et al. 2021) over start states: replay by value loss",
)
def _plr(settings: PlrSettings, context: BuildContext) -> PrioritizedReplay:
    return PrioritizedReplay(context.space, update_every=context.update_every, **vars(settings))
