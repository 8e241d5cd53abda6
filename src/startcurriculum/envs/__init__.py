"""Vectorized tasks and their Gymnasium faces."""

from startcurriculum.envs.continuous_maze import ContinuousMaze
from startcurriculum.envs.discrete_maze import DiscreteMaze
from startcurriculum.envs.layout import MazeLayout, load_layout, paper_layout, parse_layout

__all__ = [
    "ContinuousMaze",
    "DiscreteMaze",
    "MazeLayout",
    "load_layout",
    "paper_layout",
    "parse_layout",
]
