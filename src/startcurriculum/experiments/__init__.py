"""Runs: configuration, run directories, the training loop, resume."""

from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory

__all__ = ["RunDirectory", "TrainConfig"]
