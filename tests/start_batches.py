"""What the tests of the start generators share: a small grid of starts and batches of
episodes that stand at their starts."""

from __future__ import annotations

import numpy as np

from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch


def walled_grid(continuous: bool = False) -> GridStartSpace:
    """3 × 3 cells, the centre a wall, the goal in the corner (2, 2); bounds [-0.5, 2.5]²."""
    free = np.ones((3, 3), bool)
    free[1, 1] = False
    return GridStartSpace(free=free, goal=(2, 2), continuous=continuous)


def standing_batch(starts, success, advantages=None, lengths=None) -> TrajectoryBatch:
    """Episodes whose states all sit at their start (``lengths`` steps each, default 1)."""
    starts = np.asarray(starts, float).reshape(-1, 2)
    n = starts.shape[0]
    lengths = np.ones(n, np.int64) if lengths is None else np.asarray(lengths, np.int64)
    return TrajectoryBatch(
        states=np.repeat(starts, lengths, axis=0),
        episode=np.repeat(np.arange(n), lengths),
        success=np.asarray(success, bool),
        lengths=lengths,
        starts=starts,
        advantages=None if advantages is None else np.asarray(advantages, float),
    )
