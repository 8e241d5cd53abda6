"""Value disagreement sampling: bootstrap resamples, the ensemble's hand gradient and its
training, the disagreement, sampling over cells and proposals, torch's global stream untouched,
resume, bad settings."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from startcurriculum.baselines import BASELINES, StartGenerator, ValueDisagreement  # noqa: E402
from startcurriculum.baselines.vds import ValueEnsemble, bootstrap_counts  # noqa: E402
from startcurriculum.spaces import FiniteStartSet, GridStartSpace  # noqa: E402
from startcurriculum.types import TrajectoryBatch  # noqa: E402


def grid(continuous: bool = True) -> GridStartSpace:
    return GridStartSpace(free=np.ones((4, 3), bool), goal=(3, 2), continuous=continuous)


def episodes(rng: np.random.Generator, n: int = 30) -> TrajectoryBatch:
    starts = rng.uniform([-0.5, -0.5], [3.5, 2.5], size=(n, 2))
    lengths = rng.integers(1, 4, size=n)
    return TrajectoryBatch(
        states=np.repeat(starts, lengths, axis=0),
        episode=np.repeat(np.arange(n), lengths),
        success=starts[:, 0] > 1.5,
        lengths=lengths,
        starts=starts,
    )


def test_is_a_start_generator_and_registered() -> None:
    assert isinstance(ValueDisagreement(grid()), StartGenerator)
    assert "vds" in BASELINES


def test_a_bootstrap_draws_as_many_episodes_as_the_batch_has_for_each_member() -> None:
    counts = bootstrap_counts(7, 3, np.random.default_rng(0))
    assert counts.shape == (3, 7) and (counts.sum(axis=1) == 7).all() and (counts >= 0).all()
    assert not (counts == 1).all()  # with replacement: some drawn twice, some not at all
    again = bootstrap_counts(7, 3, np.random.default_rng(0))
    np.testing.assert_array_equal(counts, again)


def test_the_hand_gradient_is_autograds() -> None:
    ensemble = ValueEnsemble(grid(), 3, (64, 64), 1e-3, seed=0)
    rng = np.random.default_rng(0)
    states, targets = rng.uniform(-0.5, 2.5, (40, 2)), (rng.random(40) < 0.5).astype(float)
    rows = rng.integers(40, size=(1, 3, 16))
    x, y, block = ensemble.inputs(states), torch.as_tensor(targets, dtype=torch.float32), rows[0]
    err = ensemble.forward(x[block]) - y[block]
    (err * err).mean(dim=1).sum().backward()
    params = [*ensemble.weights, *ensemble.biases]
    expected = [p.grad.clone() for p in params]
    ensemble.optimizer.step = lambda: None  # keep the weights: only the gradients are compared
    ensemble.fit(states, targets, rows)
    for want, p in zip(expected, params, strict=True):
        torch.testing.assert_close(p.grad, want, rtol=1e-6, atol=1e-7)


def test_the_members_learn_the_outcomes() -> None:
    space = grid()
    generator = ValueDisagreement(space, update_every=1, seed=3)
    rng = np.random.default_rng(0)
    for _ in range(60):  # success exactly where x > 1.5
        generator.observe(episodes(rng, n=64))
    values = generator.ensemble.predict(np.array([[0.0, 1.0], [3.0, 1.0]]))
    assert values.shape == (3, 2)
    assert (values[:, 0] < 0.25).all() and (values[:, 1] > 0.75).all()


def test_members_start_apart_and_leave_torchs_global_stream_alone() -> None:
    before = torch.random.get_rng_state()
    generator = ValueDisagreement(grid(), ensemble=3, seed=4)
    assert torch.equal(before, torch.random.get_rng_state())
    states = np.array([[0.0, 0.0], [3.0, 2.0]])
    assert np.all(generator.disagreement(states) >= 0)
    first = generator.ensemble.predict(states)
    assert not np.allclose(first[0], first[1])  # their own initial weights
    again = ValueDisagreement(grid(), ensemble=3, seed=4)
    np.testing.assert_array_equal(again.ensemble.predict(states), first)


def test_agreeing_members_give_uniform_starts_over_the_cells() -> None:
    space = grid(continuous=False)
    generator = ValueDisagreement(space, update_every=1)
    with torch.no_grad():  # every member a copy of the first
        for p in [*generator.ensemble.weights, *generator.ensemble.biases]:
            p[1:] = p[0]
    generator.observe(TrajectoryBatch(np.zeros((0, 2)), np.zeros(0, int), np.zeros(0, bool),
                                      np.zeros(0, int), np.zeros((0, 2))))  # fmt: skip
    np.testing.assert_allclose(generator.probabilities, np.full(12, 1 / 12))
    starts = generator.sample(3000, np.random.default_rng(0))
    _, counts = np.unique(space.cell_index(starts), return_counts=True)
    assert counts.size == 12 and np.all(np.abs(counts / 3000 - 1 / 12) < 0.025)


def test_starts_follow_the_disagreement() -> None:
    space = grid()
    generator = ValueDisagreement(space, update_every=1, seed=1)
    rng = np.random.default_rng(0)
    generator.observe(episodes(rng))
    spread = generator.disagreement(space.cell_center(space.free_cells))
    np.testing.assert_allclose(generator.probabilities, spread / spread.sum())
    starts = generator.sample(4000, rng)
    assert space.is_feasible(starts).all()
    share = np.bincount(space.cell_index(starts), minlength=12) / 4000
    top = int(np.argmax(generator.probabilities))
    assert share[top] == pytest.approx(generator.probabilities[top], abs=0.03)


def test_proposals_on_a_space_without_cells() -> None:
    states = np.random.default_rng(0).uniform(-1, 1, size=(500, 3))
    space = FiniteStartSet(states, initial=states[:5], goal=np.zeros(3))
    generator = ValueDisagreement(space, update_every=1, proposals=50)
    before = generator.sample(10, np.random.default_rng(1))
    assert all(any(np.array_equal(s, i) for i in states[:5]) for s in before)  # initial ones
    generator.observe(
        TrajectoryBatch(
            states[:20], np.arange(20), np.arange(20) % 2 == 0, np.ones(20, int), states[:20]
        )  # fmt: skip
    )
    assert generator.candidates.shape == (50, 3)
    after = generator.sample(100, np.random.default_rng(2))
    assert all(any(np.array_equal(s, c) for c in generator.candidates) for s in after)


def test_a_resumed_generator_continues_identically() -> None:
    rng = np.random.default_rng(0)
    whole = ValueDisagreement(grid(), update_every=2, seed=2)
    whole.observe(episodes(rng))
    resumed = ValueDisagreement(grid(), update_every=2, seed=9)
    resumed.load_state_dict(pickle.loads(pickle.dumps(whole.state_dict())))
    follow = episodes(rng)
    assert whole.observe(follow) and resumed.observe(follow)
    np.testing.assert_allclose(whole.probabilities, resumed.probabilities)
    np.testing.assert_array_equal(
        whole.sample(20, np.random.default_rng(5)), resumed.sample(20, np.random.default_rng(5))
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"ensemble": 1}, "ensemble must be at least 2, got 1"),
        ({"proposals": 0}, "proposals must be positive, got 0"),
        ({"fit_steps": 0}, "fit_steps must be positive, got 0"),
        ({"minibatch": 0}, "minibatch must be positive, got 0"),
        ({"learning_rate": 0.0}, "learning_rate must be a positive number, got 0.0"),
    ],
)
def test_bad_settings_are_one_clear_error(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ValueDisagreement(grid(), **options)
