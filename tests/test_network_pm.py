"""Network PM models and SG on proposal states: probes, walls, the arena edge, the curriculum."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from startcurriculum import SpatialGradient, StartCurriculum, TemporalGain
from startcurriculum.performance.network import CriticPerformance, StartValueNetwork
from startcurriculum.selection import probe_gradient_norm
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch


def open_space(nx=10, ny=6, wall_column=None) -> GridStartSpace:
    free = np.ones((nx, ny), bool)
    if wall_column is not None:
        free[wall_column, : ny - 1] = False
    return GridStartSpace(free=free, goal=(nx - 1, 0), continuous=True)


def ramp(states: np.ndarray) -> np.ndarray:
    return 0.1 * states[:, 0]


def test_probe_gradient_central_edge_and_wall():
    space = open_space(wall_column=5)
    candidates = np.array([[2.0, 2.0], [0.2, 2.0], [4.3, 2.0], [4.3, 5.0]])
    score = probe_gradient_norm(ramp, candidates, ramp(candidates), 1.0, space.is_feasible)
    # (2, 2): central ½(0.3 − 0.1) = 0.1; y flat.
    # (0.2, 2): x − 1 = −0.8 leaves the arena → one-sided ½(J(1.2) − J(0.2)) = 0.05.
    # (4.3, 2): x + 1 = 5.3 lies in the wall column → one-sided ½(J(4.3) − J(3.3)) = 0.05;
    #   y ± 1 stay free (x = 4.3 is column 4).
    # (4.3, 5): the wall stops at y = 4, so x + 1 = 5.3 at y = 5 is free → central 0.1;
    #   y + 1 = 6 is outside → y one-sided ½(J − J) = 0.
    np.testing.assert_allclose(score, [0.1, 0.05, 0.05, 0.1])
    full = probe_gradient_norm(
        ramp, candidates, ramp(candidates), 1.0, space.is_feasible, half_one_sided=False
    )
    np.testing.assert_allclose(full, [0.1, 0.1, 0.1, 0.1])


def test_probe_gradient_is_one_batched_call_and_checks_delta():
    calls = []

    def predict(states):
        calls.append(states.shape[0])
        return ramp(states)

    candidates = np.array([[2.0, 2.0], [3.0, 3.0], [5.0, 1.0]])
    probe_gradient_norm(predict, candidates, ramp(candidates), 1.0)
    assert calls == [3 * 4]
    with pytest.raises(ValueError, match="delta must be positive"):
        probe_gradient_norm(predict, candidates, ramp(candidates), -1.0)
    with pytest.raises(ValueError, match="delta must be positive"):
        SpatialGradient(delta=0.0)


def ramp_batch(space: GridStartSpace, repeats: int = 10) -> TrajectoryBatch:
    """Every cell centre ``repeats`` times, round(10·J) of them successful: the least-squares
    fit of the 0/1 outcomes is J(s) = 0.1·x exactly."""
    centres = space.cell_center(space.free_cells)
    states = np.repeat(centres, repeats, axis=0)
    wins = np.round(ramp(centres) * repeats).astype(int)
    success = (np.arange(repeats)[None, :] < wins[:, None]).reshape(-1)
    n = states.shape[0]
    return TrajectoryBatch(states, np.arange(n), success, np.ones(n, int), states)


def test_start_value_network_learns_a_ramp_and_sg_matches_its_gradient():
    torch.manual_seed(0)
    space = open_space()
    model = StartValueNetwork(space, hidden=(32, 32), fit_iters=50)
    batch = ramp_batch(space)
    for _ in range(6):
        model.observe(batch)
    centres = space.cell_center(space.free_cells)
    np.testing.assert_allclose(model.predict(centres), ramp(centres), atol=0.04)
    interior = np.array([[3.0, 2.5], [5.0, 1.5], [7.0, 3.0]])
    score = probe_gradient_norm(model.predict, interior, model.predict(interior), 1.0)
    np.testing.assert_allclose(score, 0.1, rtol=0.25)


def test_curriculum_over_proposals_with_a_network():
    torch.manual_seed(1)
    space = open_space()
    model = StartValueNetwork(space, hidden=(16,), fit_iters=10)
    curriculum = StartCurriculum(
        space, model, SpatialGradient(), update_every=2, proposals=50,
        rng=np.random.default_rng(3),
    )  # fmt: skip
    first = curriculum.sample(20, np.random.default_rng(0))
    assert np.all(np.abs(first - [9, 0]) <= 0.5)  # inside the goal cell before any update
    batch = ramp_batch(space, repeats=2)
    assert [curriculum.observe(batch) for _ in range(2)] == [False, True]
    assert curriculum.candidates.shape == (50, 2) and space.is_feasible(curriculum.candidates).all()
    assert curriculum.probabilities.shape == (50,)
    assert curriculum.probabilities.sum() == pytest.approx(1.0)
    starts = curriculum.sample(30, np.random.default_rng(0))
    assert all(any(np.array_equal(s, c) for c in curriculum.candidates) for s in starts)

    clone = StartCurriculum(
        space, StartValueNetwork(space, hidden=(16,), fit_iters=10), SpatialGradient(),
        update_every=2, proposals=50,
    )  # fmt: skip
    clone.load_state_dict(curriculum.state_dict())
    np.testing.assert_array_equal(clone.candidates, curriculum.candidates)
    a = clone.sample(5, np.random.default_rng(9))
    np.testing.assert_array_equal(a, curriculum.sample(5, np.random.default_rng(9)))


def test_temporal_gain_on_a_network_uses_the_previous_model():
    space = open_space()

    class Shifting:
        tabular, fits_before_training = False, False

        def __init__(self):
            self.level = 0.0

        def observe(self, batch):
            pass

        def refit(self):
            self.level += 0.5

        def predict(self, states):
            return self.level * (states[:, 0] > 4.5)

        def snapshot(self):
            frozen = Shifting()
            frozen.level = self.level
            return frozen

        def state_dict(self):
            return {"level": self.level}

        def load_state_dict(self, state):
            self.level = state["level"]

    curriculum = StartCurriculum(
        space, Shifting(), TemporalGain(0.2), update_every=1, proposals=200,
        rng=np.random.default_rng(0),
    )  # fmt: skip
    batch = ramp_batch(space, 1)
    curriculum.observe(batch)
    curriculum.observe(batch)  # J rose by 0.5 right of x = 4.5 only
    right = curriculum.candidates[:, 0] > 4.5
    np.testing.assert_allclose(curriculum.previous, 0.5 * right)
    assert (
        curriculum.probabilities[~right].sum() == 0 and curriculum.probabilities[right].sum() > 0.99
    )


def test_critic_performance_probes_the_value_function():
    space = open_space()
    value_fn = torch.nn.Linear(4, 1)
    with torch.no_grad():
        value_fn.weight[:] = torch.tensor([[5.0, 5.0, 0.1, 0.0]])  # vx, vy, x, y
        value_fn.bias[:] = 0.0

    def observe_states(states):  # zero velocity, then the position
        return np.concatenate([np.zeros_like(states), states], axis=1)

    model = CriticPerformance(space, value_fn, observe_states)
    np.testing.assert_allclose(model.predict(np.array([[3.0, 1.0]])), [0.3], rtol=1e-6)
    frozen = model.snapshot()
    with torch.no_grad():
        value_fn.weight[0, 2] = 0.2
    np.testing.assert_allclose(frozen.predict(np.array([[3.0, 1.0]])), [0.3], rtol=1e-6)
    np.testing.assert_allclose(model.predict(np.array([[3.0, 1.0]])), [0.6], rtol=1e-6)


def test_temporal_gain_on_a_model_fit_every_batch():
    """A PMN is fit in observe(), before the update: J_{i-l} must be the model frozen at the
    previous update, not the model after this batch (which would make every gain 0)."""
    space = open_space()

    class FitsInObserve:
        tabular, fits_before_training = False, False

        def __init__(self, level=0.0):
            self.level = level

        def observe(self, batch):
            self.level += 0.25

        def refit(self):
            pass

        def predict(self, states):
            return self.level * (states[:, 0] > 4.5)

        def snapshot(self):
            return FitsInObserve(self.level)

        def state_dict(self):
            return {"level": self.level}

        def load_state_dict(self, state):
            self.level = state["level"]

    def fresh():
        return StartCurriculum(
            space, FitsInObserve(), TemporalGain(0.2), update_every=2, proposals=100,
            rng=np.random.default_rng(0),
        )  # fmt: skip

    curriculum = fresh()
    batch = ramp_batch(space, 1)
    for _ in range(4):
        curriculum.observe(batch)
    right = curriculum.candidates[:, 0] > 4.5
    # levels 0.5 at the first update and 1.0 at the second: previous is the first model
    np.testing.assert_allclose(curriculum.values, 1.0 * right)
    np.testing.assert_allclose(curriculum.previous, 0.5 * right)
    assert curriculum.probabilities[~right].sum() == 0

    clone = fresh()
    clone.load_state_dict(curriculum.state_dict())
    for c in (curriculum, clone):
        c.observe(batch)
        c.observe(batch)
    np.testing.assert_allclose(clone.previous, curriculum.previous)
    np.testing.assert_allclose(clone.previous, 1.0 * (clone.candidates[:, 0] > 4.5))
