"""Shared data types: a batch of whole episodes as flat arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        )
