"""Value disagreement sampling over start states (Zhang, Abbeel, Pinto 2020, "Automatic
Curriculum Learning through Value Disagreement", NeurIPS).

An ensemble of K performance networks J_1 … J_K on the start sub-space (:class:`ValueEnsemble`:
K MLPs with their own initial weights, computed together), each trained on its own bootstrap
resample of every iteration's episodes: the episodes are drawn with replacement (as many as
there are), and the member takes ``fit_steps`` Adam steps on minibatches of ``minibatch``
states of its resample, with each state's target its episode's 0/1 outcome (the PMN's
Monte-Carlo estimate of the goal-reaching probability). The members keep their weights and
Adam's moments from one iteration to the next, as Zhang et al.'s value ensemble learns beside
the policy. Every ``update_every`` iterations the candidates — the free cells of a space with
cells, else ``proposals`` states drawn uniformly — get

    P(s) ∝ std_k J_k(s)   (J_k clipped to [0, 1]; uniform over the candidates where all are 0),

and starts are drawn from it: a cell's start uniform inside the cell (its centre on a discrete
space), a proposal's the proposal itself. Where the ensemble disagrees, the outcome is still
uncertain: Zhang et al. sample goals so; here, starts. Before the first update the starts are
the space's initial ones (the goal's neighbourhood), as for the PM-based curricula.

Cost: ``fit_steps`` batched passes over K × ``minibatch`` states an iteration, whatever the
batch's size (an update of the 528-cell map in ``benchmarks/bench_generators.py``: ≤ 10 ms).
A full-batch L-BFGS fit of each member (10 iterations on 3,200 states) cost 75 ms there.

This module imports torch.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from startcurriculum.baselines.base import BASELINES, check_integer
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.registry import BuildContext
from startcurriculum.spaces import StartSpace, input_bounds


def bootstrap_counts(episodes: int, members: int, rng: np.random.Generator) -> np.ndarray:
    """(members, episodes) times each episode is drawn into each member's resample: as many
    draws with replacement as there are episodes, per member."""
    picks = rng.integers(episodes, size=(members, episodes))
    return np.stack([np.bincount(row, minlength=episodes) for row in picks])


class ValueEnsemble:
    """K ReLU MLPs on the start sub-space, ``(in → hidden… → 1)`` each, as stacked weights
    (K, fan_in, fan_out) computed by batched matrix products. Member k starts from the
    weights an ``nn.Linear`` stack gets under ``torch.manual_seed(seed · 1000 + k)``; torch's
    global stream is left as it was. Inputs are scaled to [-1, 1] over the space's bounds (a
    finite set's own extent where it is unbounded)."""

    def __init__(
        self,
        space: StartSpace,
        members: int,
        hidden: tuple[int, ...],
        learning_rate: float,
        seed: int,
    ):
        import torch
        from torch import nn

        nets = []
        with torch.random.fork_rng(devices=[]):
            for k in range(members):
                torch.manual_seed(int(seed) * 1000 + k)
                widths = [space.dim, *hidden, 1]
                nets.append([nn.Linear(a, b) for a, b in itertools.pairwise(widths)])
        self.weights = [
            torch.stack([net[i].weight.detach().T for net in nets]).contiguous().requires_grad_()
            for i in range(len(nets[0]))
        ]
        self.biases = [
            torch.stack([net[i].bias.detach()[None, :] for net in nets]).requires_grad_()
            for i in range(len(nets[0]))
        ]
        self.optimizer = torch.optim.Adam(
            [*self.weights, *self.biases], lr=learning_rate, fused=True
        )
        low, high = input_bounds(space)
        self._centre = torch.as_tensor((low + high) / 2, dtype=torch.float32)
        self._scale = torch.as_tensor((high - low) / 2, dtype=torch.float32)

    @property
    def members(self) -> int:
        return int(self.weights[0].shape[0])

    def inputs(self, states: np.ndarray) -> Any:
        """Scaled float32 inputs of states (n, d), a tensor."""
        import torch

        x = torch.as_tensor(np.asarray(states, dtype=np.float32))
        return (x - self._centre) / self._scale

    def forward(self, x: Any) -> Any:
        """Every member's output on its own inputs x (K, m, d): (K, m)."""
        import torch

        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = torch.relu(x)
        return x.squeeze(-1)

    def predict(self, states: np.ndarray) -> np.ndarray:
        """(K, n) every member's J at states (n, d), unclipped, float64."""
        import torch

        x = self.inputs(states)
        with torch.no_grad():
            out = self.forward(x.expand(self.members, *x.shape).contiguous())
        return out.double().numpy()

    def fit(self, states: np.ndarray, targets: np.ndarray, rows: np.ndarray) -> None:
        """Adam steps, one per (K, m) block of ``rows`` (steps, K, m): member k's step on
        ``states[rows[s, k]]`` against ``targets`` there, mean squared error."""
        import torch

        x = self.inputs(states)
        y = torch.as_tensor(np.asarray(targets, dtype=np.float32))
        index = torch.as_tensor(rows)
        threshold_backward = torch.ops.aten.threshold_backward
        with torch.no_grad():
            for block in index:
                # Forward, keeping every layer's input; then the gradient of the sum over
                # members of each member's mean squared error by hand (autograd's own steps,
                # without its engine): the members' gradients stay their own.
                layers = [x[block]]
                for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
                    z = torch.baddbmm(b, layers[-1], w)
                    layers.append(torch.relu(z) if i < len(self.weights) - 1 else z)
                grad = (layers.pop() - y[block].unsqueeze(-1)).mul_(2.0 / block.shape[1])
                for i in range(len(self.weights) - 1, -1, -1):
                    below = layers[i]
                    self.weights[i].grad = torch.bmm(below.transpose(1, 2), grad)
                    self.biases[i].grad = grad.sum(dim=1, keepdim=True)
                    if i:
                        grad = threshold_backward(
                            torch.bmm(grad, self.weights[i].transpose(1, 2)), below, 0
                        )
                self.optimizer.step()

    def state_dict(self) -> dict[str, object]:
        return {
            "weights": [w.detach().clone() for w in self.weights],
            "biases": [b.detach().clone() for b in self.biases],
            "optimizer": self.optimizer.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        import torch

        with torch.no_grad():
            for mine, saved in zip(self.weights, state["weights"], strict=True):
                mine.copy_(saved)
            for mine, saved in zip(self.biases, state["biases"], strict=True):
                mine.copy_(saved)
        self.optimizer.load_state_dict(state["optimizer"])


class ValueDisagreement:
    """VDS start generation; see :mod:`startcurriculum.baselines.vds`. ``seed`` seeds the
    members' initial weights (torch's global stream is left as it was) and, with ``rng``,
    the bootstrap draws and proposals."""

    def __init__(
        self,
        space: StartSpace,
        update_every: int = 5,
        ensemble: int = 3,
        proposals: int = 1000,
        hidden: tuple[int, ...] = (64, 64),
        fit_steps: int = 10,
        minibatch: int = 128,
        learning_rate: float = 1e-3,
        seed: int = 0,
        rng: np.random.Generator | None = None,
    ):
        self.update_every = check_integer("update_every (l)", update_every, 1)
        VdsSettings(ensemble, proposals, fit_steps, minibatch, learning_rate)  # the checks
        self.space = space
        self.proposals = int(proposals)
        self.fit_steps = int(fit_steps)
        self.minibatch = int(minibatch)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.ensemble = ValueEnsemble(space, int(ensemble), tuple(hidden), learning_rate, seed)
        self._cells = space.cells
        self.extra_steps = 0
        self.iteration = 0
        self.updates = 0
        self.candidates = np.zeros((0, space.dim))  # states, or the free cells' flat indices
        self.probabilities = np.zeros(0)
        self.last_disagreement = math.nan

    # -- the seam ---------------------------------------------------------------------------
    def begin(self) -> None:
        """Nothing to prepare: until the first update the starts are the initial ones."""

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n starts from the candidates by their disagreement (the initial starts before the
        first update)."""
        if self.probabilities.size == 0:
            return np.asarray(self.space.sample_initial(n, rng), dtype=float).reshape(n, -1)
        picks = rng.choice(self.probabilities.size, size=n, p=self.probabilities)
        if self._cells is not None:
            cells = self._cells.free_cells[picks]
            return np.asarray(self._cells.sample_in_cells(cells, rng), dtype=float)
        return self.candidates[picks].copy()

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Train each member on its bootstrap resample of the episodes; every
        ``update_every`` iterations recompute P over the candidates (True)."""
        if batch.num_episodes:
            self._fit(batch)
        self.iteration += 1
        if self.iteration % self.update_every:
            return False
        if self._cells is not None:
            states = self._cells.cell_center(self._cells.free_cells).astype(float)
        else:
            states = np.asarray(self.space.sample_uniform(self.proposals, self.rng), dtype=float)
            self.candidates = states
        spread = self.disagreement(states)
        self.last_disagreement = float(spread.mean())
        total = spread.sum()
        self.probabilities = (
            spread / total if total > 0 else np.full(spread.size, 1.0 / spread.size)
        )
        self.updates += 1
        return True

    def _fit(self, batch: TrajectoryBatch) -> None:
        """``fit_steps`` minibatches of each member's resample: rows drawn in proportion to
        the times their episode was drawn into it (one member's draws after another's)."""
        counts = bootstrap_counts(batch.num_episodes, self.ensemble.members, self.rng)
        weights = counts[:, batch.episode].astype(float)  # (K, rows)
        cumulative = np.cumsum(weights, axis=1)
        rows = np.empty((self.fit_steps, self.ensemble.members, self.minibatch), dtype=np.int64)
        for k in range(self.ensemble.members):
            u = self.rng.random((self.fit_steps, self.minibatch)) * cumulative[k, -1]
            rows[:, k] = np.searchsorted(cumulative[k], u, side="right")
        self.ensemble.fit(batch.states, batch.success[batch.episode], rows)

    def disagreement(self, states: np.ndarray) -> np.ndarray:
        """std over the members of their J (clipped to [0, 1]) at ``states``."""
        return np.clip(self.ensemble.predict(states), 0.0, 1.0).std(axis=0)

    # -- reporting --------------------------------------------------------------------------
    def stats(self) -> dict[str, float]:
        """``vds_disagreement``: the mean std over the candidates at the last update (NaN
        before it)."""
        return {"vds_disagreement": float(self.last_disagreement)}

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "ensemble": self.ensemble.state_dict(),
            "candidates": self.candidates.copy(),
            "probabilities": self.probabilities.copy(),
            "last_disagreement": self.last_disagreement,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.ensemble.load_state_dict(state["ensemble"])
        self.candidates = np.array(state["candidates"], dtype=float).reshape(-1, self.space.dim)
        self.probabilities = np.array(state["probabilities"], dtype=float).reshape(-1)
        self.last_disagreement = float(state["last_disagreement"])
        self.rng.bit_generator.state = state["rng"]


@dataclass
class VdsSettings:
    """The ensemble's size, the proposals of a space without cells, the members' training."""

    ensemble: int = field(default=3, metadata={"help": "VDS: networks in the ensemble (K)"})
    proposals: int = field(
        default=1000, metadata={"help": "VDS: candidate starts on a space without cells"}
    )
    fit_steps: int = field(
        default=10, metadata={"help": "VDS: Adam steps of every member per iteration"}
    )
    minibatch: int = field(
        default=128, metadata={"help": "VDS: states of a member's resample per Adam step"}
    )
    learning_rate: float = field(default=1e-3, metadata={"help": "VDS: the members' Adam step"})

    def __post_init__(self) -> None:
        check_integer("ensemble", self.ensemble, 2)
        check_integer("proposals", self.proposals, 1)
        check_integer("fit_steps", self.fit_steps, 1)
        check_integer("minibatch", self.minibatch, 1)
        rate = self.learning_rate
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 < rate < math.inf:
            raise ValueError(f"learning_rate must be a positive number, got {rate!r}")


@BASELINES.register(
    "vds",
    VdsSettings,
    "value disagreement sampling (Zhang et al. 2020): starts where an ensemble of J disagrees",
)
def _vds(settings: VdsSettings, context: BuildContext) -> ValueDisagreement:
    return ValueDisagreement(
        context.space,
        update_every=context.update_every,
        seed=context.seed,
        rng=context.rng,
        **vars(settings),
    )
