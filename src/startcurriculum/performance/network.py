"""Performance measure networks (PMN, paper §4.1.2): J predicted at arbitrary states.

Two kinds, both behind the :class:`~startcurriculum.performance.base.PerformanceModel`
interface with ``tabular = False`` (the curriculum then selects over proposal states):

- :class:`StartValueNetwork` — a separate network on the controllable sub-space s̄, fit to
  the undiscounted 0/1 outcome of every visited state (docs/paper-settings.md §9; the key-insertion
  PMN);
- :class:`CriticPerformance` — TRPO's own critic on the full observation, probed with the
  observation of s̄ at zero velocity (the paper's Fig. 3 "SG PMN" in the continuous maze).

This module imports torch; the rest of ``startcurriculum.performance`` does not.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.rl.fitting import lbfgs_step_or_keep, squared_error_backward
from startcurriculum.spaces import StartSpace, input_bounds


def _mlp(in_dim: int, hidden: Sequence[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    layers.append(nn.Linear(in_dim, 1))
    return nn.Sequential(*layers)


class StartValueNetwork:
    """J_φ(s̄): an MLP on the start sub-space, fit by full-batch L-BFGS after every iteration.

    Each :meth:`observe` fits the network (at most ``fit_iters`` L-BFGS iterations) on the
    mean squared error between J_φ(s̄_t) and the episode's 0/1 outcome, over every state of
    the batch — a Monte-Carlo estimate of the goal-reaching probability from s̄_t. Inputs are
    scaled to [-1, 1] over the space's bounds (a finite set's own extent where it is
    unbounded). :meth:`refit` has nothing left to do: the
    released implementation fits the PMN every iteration, not every l (docs/paper-settings.md §9).
    """

    tabular = False
    fits_before_training = False

    def __init__(
        self,
        space: StartSpace,
        hidden: Sequence[int] = (64, 64, 64),
        fit_iters: int = 25,
    ):
        if fit_iters <= 0:
            raise ValueError(f"fit_iters must be positive, got {fit_iters}")
        self.space = space
        self.fit_iters = int(fit_iters)
        self.net = _mlp(space.dim, hidden)
        low, high = input_bounds(space)
        self._centre = torch.as_tensor((low + high) / 2, dtype=torch.float32)
        self._scale = torch.as_tensor((high - low) / 2, dtype=torch.float32)

    def _inputs(self, states: np.ndarray) -> torch.Tensor:
        x = torch.as_tensor(np.asarray(states, dtype=np.float32))
        return (x - self._centre) / self._scale

    def observe(self, batch: TrajectoryBatch) -> None:
        if batch.states.shape[0] == 0:
            return
        x = self._inputs(batch.states)
        y = torch.as_tensor(batch.success[batch.episode].astype(np.float32))
        optimizer = torch.optim.LBFGS(
            self.net.parameters(), max_iter=self.fit_iters, line_search_fn="strong_wolfe"
        )

        def predict(rows: torch.Tensor) -> torch.Tensor:
            return self.net(rows).squeeze(-1)

        def closure() -> torch.Tensor:
            optimizer.zero_grad()
            return squared_error_backward(predict, x, y)

        lbfgs_step_or_keep(optimizer, closure)

    def refit(self) -> None:
        """Nothing to do: the network is fit on every batch in :meth:`observe`."""

    def predict(self, states: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.net(self._inputs(states)).squeeze(-1).double().numpy()

    def snapshot(self) -> StartValueNetwork:
        """A copy of the model as it is now, unaffected by later fits (TPG's J_{i-l}); it
        shares the start space, which fits do not change (and which may hold a task's
        simulator, as the key insertion's feasibility check does)."""
        return copy.deepcopy(self, memo={id(self.space): self.space})

    def state_dict(self) -> dict[str, object]:
        return {"net": copy.deepcopy(self.net.state_dict())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.net.load_state_dict(state["net"])


class CriticPerformance:
    """TRPO's critic V(o) as J(s̄): probed at the observation of s̄ with zero velocity.

    With γ = 1 and a 0/1 goal reward the critic regresses the goal-reaching probability, so
    it is a PMN on the full observation (paper §5.2.1). It is fit by TRPO itself; this model
    only reads it. ``observe_states`` maps start states (n, d) to observations.
    """

    tabular = False
    fits_before_training = False

    def __init__(
        self,
        space: StartSpace,
        value_fn: nn.Module,
        observe_states: Callable[[np.ndarray], np.ndarray],
    ):
        self.space = space
        self.value_fn = value_fn
        self.observe_states = observe_states

    def observe(self, batch: TrajectoryBatch) -> None:
        """Nothing to learn: TRPO fits the critic on the same batch."""

    def refit(self) -> None:
        """Nothing to refit: the critic is always current."""

    def predict(self, states: np.ndarray) -> np.ndarray:
        obs = torch.as_tensor(np.asarray(self.observe_states(states), dtype=np.float32))
        with torch.no_grad():
            return self.value_fn(obs).reshape(-1).double().numpy()

    def snapshot(self) -> CriticPerformance:
        """A copy reading a frozen copy of the critic (TPG's J_{i-l})."""
        return CriticPerformance(self.space, copy.deepcopy(self.value_fn), self.observe_states)

    def state_dict(self) -> dict[str, object]:
        # The learner checkpoints the live critic too; restoring the same weights is harmless
        # and lets a frozen copy be restored on its own.
        return {"value_fn": copy.deepcopy(self.value_fn.state_dict())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if "value_fn" in state:
            self.value_fn.load_state_dict(state["value_fn"])
