"""Shared data types (kept for imports written before ``startcurriculum.episodes`` held them)."""

from startcurriculum.episodes import TrajectoryBatch

__all__ = ["TrajectoryBatch"]
