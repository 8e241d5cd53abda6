"""Value disagreement sampling over start states (Zhang, Abbeel, Pinto 2020, "Automatic
Curriculum Learning through Value Disagreement", NeurIPS).

An ensemble of K performance networks J_1 … J_K on the start sub-space (each a
:class:`~startcurriculum.performance.network.StartValueNetwork`, its own initial weights), each
fitted after every iteration on its own bootstrap resample of that iteration's episodes (drawn
with replacement, as many as there are). Every ``update_every`` iterations the candidates —
the free cells of a space with cells, else ``proposals`` states drawn uniformly — get

    P(s) ∝ std_k J_k(s)   (J_k clipped to [0, 1]; uniform over the candidates where all are 0),

and starts are drawn from it: a cell's start uniform inside the cell (its centre on a discrete
space), a proposal's the proposal itself. Where the ensemble disagrees, the outcome is still
uncertain: Zhang et al. sample goals so; here, starts. Before the first update the starts are
the space's initial ones (the goal's neighbourhood), as for the PM-based curricula.

This module imports torch (through the networks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from startcurriculum.baselines.base import BASELINES, check_integer
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.registry import BuildContext
from startcurriculum.spaces import StartSpace


def bootstrap(batch: TrajectoryBatch, rng: np.random.Generator) -> TrajectoryBatch:
    """A resample of the batch's episodes with replacement (as many as it has), renumbered."""
    e = batch.num_episodes
    picks = np.sort(rng.integers(e, size=e))
    lengths = batch.lengths[picks]
    offsets = (np.cumsum(batch.lengths) - batch.lengths)[picks]
    # each picked episode's rows: its offset plus 0 … length − 1
    within = np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    rows = np.repeat(offsets, lengths) + within
    return TrajectoryBatch(
        states=batch.states[rows],
        episode=np.repeat(np.arange(e), batch.lengths[picks]),
        success=batch.success[picks],
        lengths=batch.lengths[picks],
        starts=batch.starts[picks],
    )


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
        fit_iters: int = 10,
        seed: int = 0,
        rng: np.random.Generator | None = None,
    ):
        import torch

        from startcurriculum.performance.network import StartValueNetwork

        self.update_every = check_integer("update_every (l)", update_every, 1)
        VdsSettings(ensemble, proposals, fit_iters)  # the checks, one place
        self.space = space
        self.proposals = int(proposals)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.members = []
        with torch.random.fork_rng(devices=[]):
            for k in range(int(ensemble)):
                torch.manual_seed(int(seed) * 1000 + k)
                self.members.append(StartValueNetwork(space, hidden=hidden, fit_iters=fit_iters))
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
        """Fit each member on its bootstrap resample; every ``update_every`` iterations
        recompute P over the candidates (True)."""
        if batch.num_episodes:
            for member in self.members:
                member.observe(bootstrap(batch, self.rng))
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

    def disagreement(self, states: np.ndarray) -> np.ndarray:
        """std over the members of their J (clipped to [0, 1]) at ``states``."""
        values = np.stack([np.clip(m.predict(states), 0.0, 1.0) for m in self.members])
        return values.std(axis=0)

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
            "members": [member.state_dict() for member in self.members],
            "candidates": self.candidates.copy(),
            "probabilities": self.probabilities.copy(),
            "last_disagreement": self.last_disagreement,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        for member, saved in zip(self.members, state["members"], strict=True):
            member.load_state_dict(saved)
        self.candidates = np.array(state["candidates"], dtype=float).reshape(-1, self.space.dim)
        self.probabilities = np.array(state["probabilities"], dtype=float).reshape(-1)
        self.last_disagreement = float(state["last_disagreement"])
        self.rng.bit_generator.state = state["rng"]


@dataclass
class VdsSettings:
    """The ensemble's size, the proposals of a space without cells, the members' fits."""

    ensemble: int = field(default=3, metadata={"help": "VDS: networks in the ensemble (K)"})
    proposals: int = field(
        default=1000, metadata={"help": "VDS: candidate starts on a space without cells"}
    )
    fit_iters: int = field(
        default=10, metadata={"help": "VDS: L-BFGS iterations of each member per iteration"}
    )

    def __post_init__(self) -> None:
        check_integer("ensemble", self.ensemble, 2)
        check_integer("proposals", self.proposals, 1)
        check_integer("fit_iters", self.fit_iters, 1)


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
