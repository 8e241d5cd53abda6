"""ALP-GMM start generation: ALP by nearest neighbour, the mixture's fit and choice, sampling by
learning progress, resume, bad settings, training from the command line."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from start_batches import standing_batch, walled_grid
from startcurriculum.baselines import BASELINES, AlpGmm, StartGenerator
from startcurriculum.baselines.alp_gmm import Mixture, aic, fit_mixture, nearest_outcomes
from startcurriculum.cli import main

grid, batch = walled_grid, standing_batch


def test_is_a_start_generator_and_registered() -> None:
    assert isinstance(AlpGmm(grid()), StartGenerator)
    assert "alp-gmm" in BASELINES


def test_nearest_outcome_takes_the_latest_of_equally_near_points() -> None:
    history = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    outcomes = np.array([1.0, 0.0, 0.5])
    queries = np.array([[0.1, 0.0], [0.9, 0.2], [0.5, 0.0]])
    # (0, 0) twice: the later one (0.5); (0.5, 0) is as near to (0, 0) as to (1, 0): the latest
    np.testing.assert_array_equal(nearest_outcomes(queries, history, outcomes), [0.5, 0.0, 0.5])
    chunked = nearest_outcomes(queries, history, outcomes, chunk=1)
    np.testing.assert_array_equal(chunked, [0.5, 0.0, 0.5])


def test_aic_by_hand() -> None:
    # k = 2 in 3-D: 1 weight + 2 · 3 means + 2 · 6 covariance entries = 19 parameters
    assert aic(-10.0, 2, 3) == pytest.approx(2 * 19 + 20)


def test_em_finds_two_separate_clusters() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal([0.1, 0.1, 0.9], 0.02, size=(60, 3))
    b = rng.normal([0.9, 0.8, 0.0], 0.02, size=(40, 3))
    mixture, log_likelihood = fit_mixture(np.concatenate([a, b]), 2, np.random.default_rng(1))
    order = np.argsort(mixture.means[:, 0])
    np.testing.assert_allclose(mixture.means[order], [[0.1, 0.1, 0.9], [0.9, 0.8, 0.0]], atol=0.02)
    np.testing.assert_allclose(mixture.weights[order], [0.6, 0.4], atol=1e-6)
    one, one_likelihood = fit_mixture(np.concatenate([a, b]), 1, np.random.default_rng(1))
    assert log_likelihood > one_likelihood  # two clusters explain the data better than one


def test_alp_by_hand_on_a_grid() -> None:
    generator = AlpGmm(grid(), update_every=2, fit_window=10)
    # nothing earlier: ALP 0 for the first iteration's episodes
    assert not generator.observe(batch([[0, 0], [2, 0]], [True, False]))
    np.testing.assert_array_equal(generator.window[:, -1], [0.0, 0.0])
    # (0, 0) again, now failed: |0 − 1| = 1; (2, 1)'s nearest earlier start is (2, 0), also failed
    assert generator.observe(batch([[0, 0], [2, 1]], [False, False]))
    np.testing.assert_array_equal(generator.window[:, -1], [0.0, 0.0, 1.0, 0.0])
    # the window's starts are scaled to [0, 1] over the bounds [-0.5, 2.5]
    np.testing.assert_allclose(generator.window[2, :2], [0.5 / 3, 0.5 / 3])
    assert generator.updates == 1 and generator.mixture is not None
    assert generator.stats()["alp_mean"] == pytest.approx(0.25)


def test_the_mixture_is_refitted_once_fit_rate_episodes_came_in() -> None:
    generator = AlpGmm(grid(), update_every=1, fit_rate=5)
    four = batch([[0, 0], [2, 0], [0, 2], [2, 1]], [True, False, True, False])
    assert generator.observe(four) and generator.fits == 1  # the first fit: no mixture yet
    assert generator.observe(four) and generator.fits == 1  # 4 episodes since: not yet
    assert generator.observe(four) and generator.fits == 2  # 8 ≥ 5
    assert generator.stats()["alp_fits"] == 2.0 and generator.updates == 3


def test_components_are_chosen_in_proportion_to_their_progress() -> None:
    generator = AlpGmm(grid())
    generator.mixture = Mixture(
        np.full(3, 1 / 3), np.array([[0.1, 0.1, 0.3], [0.5, 0.9, 0.1], [0.9, 0.9, -0.05]]),
        np.repeat(np.eye(3)[None] * 0.01, 3, axis=0),
    )  # fmt: skip
    np.testing.assert_allclose(generator.component_probabilities(), [0.75, 0.25, 0.0])
    generator.mixture.means[:, -1] = 0.0
    np.testing.assert_allclose(generator.component_probabilities(), [1 / 3] * 3)


def _progress_at_one_corner(generator: AlpGmm) -> None:
    """Results flip at the cell (0, 2) and stay put elsewhere: progress only there."""
    cells = np.array([[0, 0], [0, 1], [0, 2], [1, 0], [1, 2], [2, 0], [2, 1], [2, 2]], float)
    for k in range(10):
        success = np.array([True] * 8)
        success[2] = k % 2 == 0  # (0, 2) alternates
        generator.observe(batch(np.repeat(cells, 5, axis=0), np.repeat(success, 5)))


@pytest.mark.parametrize("continuous", [False, True])
def test_starts_go_where_the_learning_progress_is(continuous: bool) -> None:
    space = grid(continuous)
    generator = AlpGmm(space, update_every=5, fit_window=400, fit_rate=0, random_share=0.0)
    _progress_at_one_corner(generator)
    starts = generator.sample(2000, np.random.default_rng(0))
    assert space.is_feasible(starts).all()
    if not continuous:  # cell centres only
        np.testing.assert_array_equal(starts, np.round(starts))
    near = np.all(np.abs(starts - [0.0, 2.0]) <= 0.5, axis=1).mean()
    assert near > 0.5  # one cell of 8 holds most of the starts
    generator.random_share = 1.0  # all uniform: about 1/8 there
    starts = generator.sample(4000, np.random.default_rng(1))
    assert abs(np.all(np.abs(starts - [0.0, 2.0]) <= 0.5, axis=1).mean() - 1 / 8) < 0.03


def test_before_the_first_fit_starts_are_uniform() -> None:
    space = grid()
    starts = AlpGmm(space).sample(4000, np.random.default_rng(0))
    cells, counts = np.unique(space.cell_index(starts), return_counts=True)
    assert cells.size == 8 and np.all(np.abs(counts / 4000 - 1 / 8) < 0.03)


def test_a_resumed_generator_continues_identically() -> None:
    space = grid(True)
    whole = AlpGmm(space, update_every=2, rng=np.random.default_rng(3))
    _progress_at_one_corner(whole)
    resumed = AlpGmm(space, update_every=2, rng=np.random.default_rng(99))
    resumed.load_state_dict(pickle.loads(pickle.dumps(whole.state_dict())))
    for generator in (whole, resumed):
        generator.observe(batch([[0, 2], [2, 0]], [False, True]))
        generator.observe(batch([[0, 2], [2, 2]], [True, True]))
    np.testing.assert_array_equal(
        whole.sample(50, np.random.default_rng(5)), resumed.sample(50, np.random.default_rng(5))
    )
    assert whole.stats() == resumed.stats()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"outcome": "return"}, "outcome must be one of success, competence, got 'return'"),
        ({"random_share": 1.5}, r"random_share must be in \[0, 1\], got 1.5"),
        ({"fit_window": 1}, "fit_window must be at least 2, got 1"),
        ({"max_components": 1}, "max_components must be at least 2, got 1"),
        ({"fit_rate": -1}, "fit_rate must be at least 0, got -1"),
    ],
)
def test_bad_settings_are_one_clear_error(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        AlpGmm(grid(), **options)


def test_a_bad_flag_value_is_one_line(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["train", "--curriculum", "alp-gmm", "--alp-gmm-random-share", "2", "--out", str(out)]
    assert main(argv) == 2
    assert "random_share must be in [0, 1], got 2.0" in capsys.readouterr().err
    assert not out.exists()
