"""Prioritized level replay over starts: scores from GAE and without it, rank and staleness
weights by hand, the buffer's replacement rule, sampling, resume, bad settings, training."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from start_batches import standing_batch
from startcurriculum.baselines import BASELINES, PrioritizedReplay, StartGenerator
from startcurriculum.baselines.plr import episode_scores, rank_weights
from startcurriculum.spaces import GridStartSpace


def grid(continuous: bool = False) -> GridStartSpace:
    return GridStartSpace(free=np.ones((4, 3), bool), goal=(3, 2), continuous=continuous)


batch = standing_batch

A, B, C, D = [0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 1.0]


def test_is_a_start_generator_and_registered() -> None:
    assert isinstance(PrioritizedReplay(grid()), StartGenerator)
    assert "plr" in BASELINES


def test_scores_from_the_advantages_by_hand() -> None:
    episodes = batch([A, B], [False, True], advantages=[1.0, -1.0, 0.5, 2.0], lengths=[2, 2])
    np.testing.assert_allclose(episode_scores(episodes, "positive-value-loss"), [0.5, 1.25])
    np.testing.assert_allclose(episode_scores(episodes, "l1-value-loss"), [1.0, 1.25])


def test_rank_weights_by_hand() -> None:
    # ranks 1, 3, 2: h = 1, 1/3, 1/2, over their sum 11/6
    np.testing.assert_allclose(
        rank_weights(np.array([0.3, 0.1, 0.2]), 1.0), [6 / 11, 2 / 11, 3 / 11]
    )
    # a lower temperature sharpens towards the top
    assert rank_weights(np.array([0.3, 0.1, 0.2]), 0.1)[0] > 0.99


def test_the_buffer_and_its_replay_probabilities_by_hand() -> None:
    plr = PrioritizedReplay(grid(), update_every=1, buffer_size=2, temperature=1.0, staleness=0.5)
    plr.observe(batch([A, B], [False, True], advantages=[0.5, 1.0]))
    # by score: B rank 1, A rank 2 → (1/3, 2/3); both just played → staleness uniform
    np.testing.assert_allclose(plr.probabilities, [5 / 12, 7 / 12])
    plr.observe(batch([C], [False], advantages=[0.7]))  # full: C replaces the lowest, A
    np.testing.assert_array_equal(plr.states, [C, B])
    np.testing.assert_allclose(plr.scores, [0.7, 1.0])
    # ages 0 and 1 → staleness (0, 1)
    np.testing.assert_allclose(plr.probabilities, [1 / 6, 5 / 6])
    plr.observe(batch([D], [False], advantages=[0.2]))  # scores below the lowest: left out
    np.testing.assert_array_equal(plr.states, [C, B])
    np.testing.assert_allclose(plr.probabilities, [1 / 3, 2 / 3])  # ages 1 and 2
    # a replayed start takes its latest score (the mean over the iteration's episodes)
    plr.observe(batch([B, B], [True, True], advantages=[0.0, 0.2]))
    np.testing.assert_allclose(plr.scores, [0.7, 0.1])
    assert plr.stats() == {
        "plr_buffer": 2.0,
        "plr_mean_score": pytest.approx(0.4),
        "plr_replayed": 1.0,
    }


def test_without_advantages_the_score_is_an_empirical_value_loss() -> None:
    plr = PrioritizedReplay(grid(), update_every=1)
    # fresh starts: V̂ is the iteration's mean success, 1/4
    plr.observe(batch([A, B, C, D], [True, False, False, False]))
    np.testing.assert_allclose(plr.scores, [0.75, 0.25, 0.25, 0.25])
    # A again, failed: V̂(A) = 1/1 → |0 − 1| = 1
    plr.observe(batch([A], [False]))
    assert plr.scores[0] == pytest.approx(1.0)


def test_starts_recorded_in_float32_find_their_buffer_slot() -> None:
    space = grid(continuous=True)
    plr = PrioritizedReplay(space, update_every=1)
    starts = np.array([[0.123456789, 1.987654321], [2.2, 0.4]])
    plr.observe(batch(starts, [True, False], advantages=[0.3, 0.6]))
    plr.observe(batch(starts.astype(np.float32).astype(float), [True, True], advantages=[0.1, 0.1]))
    assert plr.scores.size == 2 and plr.stats()["plr_replayed"] == 1.0


def test_sampling_replays_by_the_probabilities_and_draws_fresh_starts_uniformly() -> None:
    space = grid()
    plr = PrioritizedReplay(space, update_every=1, replay_prob=1.0, temperature=1.0, staleness=0.0)
    plr.observe(batch([A, B], [False, True], advantages=[0.5, 1.0]))
    starts = plr.sample(6000, np.random.default_rng(0))
    share_b = np.all(starts == B, axis=1).mean()
    assert abs(share_b - 2 / 3) < 0.02 and np.all(
        np.all(starts == A, axis=1) | np.all(starts == B, axis=1)
    )
    plr.replay_prob = 0.0
    starts = plr.sample(6000, np.random.default_rng(1))
    _, counts = np.unique(space.cell_index(starts), return_counts=True)
    assert counts.size == 12 and np.all(np.abs(counts / 6000 - 1 / 12) < 0.02)
    assert PrioritizedReplay(space).sample(5, np.random.default_rng(2)).shape == (5, 2)  # empty


def test_a_resumed_generator_continues_identically() -> None:
    whole = PrioritizedReplay(grid(True), update_every=2, buffer_size=3)
    rng = np.random.default_rng(0)
    for _ in range(3):
        starts = whole.sample(4, rng)
        whole.observe(batch(starts, rng.random(4) < 0.5, advantages=rng.random(4)))
    resumed = PrioritizedReplay(grid(True), update_every=2, buffer_size=3)
    resumed.load_state_dict(pickle.loads(pickle.dumps(whole.state_dict())))
    follow = batch([A, C], [True, False], advantages=[0.9, 0.4])
    assert whole.observe(follow) == resumed.observe(follow)
    np.testing.assert_array_equal(
        whole.sample(20, np.random.default_rng(5)), resumed.sample(20, np.random.default_rng(5))
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"buffer_size": 0}, "buffer_size must be positive, got 0"),
        ({"replay_prob": 1.5}, r"replay_prob must be in \[0, 1\], got 1.5"),
        ({"staleness": -0.1}, r"staleness must be in \[0, 1\], got -0.1"),
        ({"temperature": 0.0}, "temperature must be positive, got 0.0"),
        ({"score": "regret"}, "score must be one of positive-value-loss, l1-value-loss"),
    ],
)
def test_bad_settings_are_one_clear_error(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PrioritizedReplay(grid(), **options)


def test_a_batch_with_non_finite_advantages_says_how_many_and_which_kind():
    from startcurriculum.episodes import check_batch
    from startcurriculum.errors import UserError

    with pytest.raises(UserError, match=r"advantages must be finite, 1 of 2 are not"):
        check_batch(batch([A], [False], advantages=[0.5, float("nan")], lengths=[2]))
    with pytest.raises(UserError, match=r"advantages must be one per state \(2,\), got \(3,\)"):
        check_batch(batch([A], [False], advantages=[0.5, 1.0, 2.0], lengths=[2]))
