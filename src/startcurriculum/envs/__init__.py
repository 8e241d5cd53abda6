"""Vectorized tasks and their Gymnasium faces."""

from startcurriculum.envs.discrete_maze import DiscreteMaze
from startcurriculum.envs.layout import MazeLayout, load_layout, paper_layout, parse_layout

__all__ = ["DiscreteMaze", "MazeLayout", "load_layout", "paper_layout", "parse_layout"]
