"""Runs: configuration, run directories, the training loop, resume."""

from startcurriculum.experiments.config import LearnerConfig, TrainConfig
from startcurriculum.experiments.rundir import RunDirectory

__all__ = ["LearnerConfig", "RunDirectory", "TrainConfig"]
