"""The rliable-style aggregates against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from startcurriculum.report.stats import (
    interquartile_mean,
    iqm_ci,
    performance_profile,
    probability_of_improvement,
    score_distribution,
    stratified_resamples,
)


def test_interquartile_mean_by_hand() -> None:
    # n = 8: the middle 50 % are exactly the 3rd to 6th values, 2, 3, 4, 5
    assert interquartile_mean(np.array([7.0, 0, 6, 1, 5, 2, 4, 3])) == pytest.approx(3.5)
    # n = 5: ranks [1.25, 3.75] cover ¾ of x₍₂₎, all of x₍₃₎ and ¾ of x₍₄₎
    assert interquartile_mean(np.array([50.0, 1, 2, 3, 10])) == pytest.approx(
        (0.75 * 2 + 3 + 0.75 * 10) / 2.5
    )
    # n = 3: [0.75, 2.25] gives weights ¼, 1, ¼ over 1.5
    assert interquartile_mean(np.array([0.0, 1.0, 4.0])) == pytest.approx((1 + 1) / 1.5)
    assert interquartile_mean(np.array([0.0, 1.0])) == pytest.approx(0.5)  # n = 2: the mean
    assert interquartile_mean(np.array([0.3])) == pytest.approx(0.3)
    # along an axis: one IQM per row
    rows = np.array([[0.0, 1, 2, 3], [4.0, 4, 0, 8]])
    np.testing.assert_allclose(interquartile_mean(rows, axis=1), [1.5, 4.0])
    with pytest.raises(ValueError, match="at least one"):
        interquartile_mean(np.array([]))


def test_interquartile_mean_as_rliable_trims_whole_values() -> None:
    # scipy.stats.trim_mean(x, 0.25): drop ⌊n/4⌋ = 1 value at each end, average the rest
    values = np.array([50.0, 1, 2, 3, 10])
    assert interquartile_mean(values, fractional=False) == pytest.approx((2 + 3 + 10) / 3)
    assert interquartile_mean(np.array([0.0, 1, 4]), fractional=False) == pytest.approx(5 / 3)
    even = np.arange(8.0)  # 4 | n: both definitions agree
    assert interquartile_mean(even, fractional=False) == interquartile_mean(even)


def test_stratified_resamples_stay_within_their_task() -> None:
    a, b = np.array([0.0, 1.0]), np.array([10.0, 20.0, 30.0])
    draw_a, draw_b = stratified_resamples([a, b], 500, np.random.default_rng(1))
    assert draw_a.shape == (500, 2) and draw_b.shape == (500, 3)
    assert set(np.unique(draw_a)) == {0.0, 1.0} and set(np.unique(draw_b)) == {10.0, 20.0, 30.0}


def test_iqm_ci_pools_tasks_and_resamples_within_them() -> None:
    # A task of constant runs resamples to itself: only the other task's runs vary.
    constant, varied = np.array([0.5, 0.5, 0.5, 0.5]), np.array([0.0, 1.0, 0.0, 1.0])
    point, low, high = iqm_ci([constant, varied], resamples=4000)
    # pooled n = 8, sorted 0 0 0.5 0.5 0.5 0.5 1 1: the middle four are all 0.5
    assert point == pytest.approx(0.5)
    # every resample holds four 0.5s, so ranks 3–6 always include 0.5s: the IQM ∈ [0.25, 0.75]
    assert 0.25 <= low <= point <= high <= 0.75
    # a single constant stratum has a degenerate interval
    assert iqm_ci(np.array([0.2, 0.2, 0.2])) == pytest.approx((0.2, 0.2, 0.2))
    # a runs × tasks matrix reads as one stratum per column
    assert iqm_ci(np.stack([constant, varied], axis=1))[0] == pytest.approx(0.5)
    # reproducible: the default generator is seeded
    assert iqm_ci([varied]) == iqm_ci([varied])


def test_performance_profile_by_hand() -> None:
    taus = np.array([0.0, 0.25, 0.5, 1.0])
    task_a = np.array([0.0, 0.5, 1.0])  # above τ: 2/3, 2/3, 1/3, 0
    task_b = np.array([0.25, 0.25])  # above τ: 1, 0, 0, 0
    expected = (np.array([2 / 3, 2 / 3, 1 / 3, 0]) + np.array([1.0, 0, 0, 0])) / 2
    np.testing.assert_allclose(score_distribution([task_a, task_b], taus), expected)
    profile, low, high = performance_profile([task_a, task_b], taus, resamples=3000)
    np.testing.assert_allclose(profile, expected)
    assert np.all(low <= profile + 1e-12) and np.all(profile <= high + 1e-12)
    # task b is constant, so at τ = 0 the band only spans task a's fractions (0 … 1)/2 + ½
    assert low[0] >= 0.5 and high[0] <= 1.0
    assert low[-1] == high[-1] == 0.0  # no score exceeds 1


def test_probability_of_improvement_by_hand() -> None:
    # task 1: x = (1, 2) against y = (1, 0, 0): pairs 1>1? tie ½; 1>0 twice; 2 beats all three
    # U = ½ + 2 + 3 = 5.5 over 6 pairs. Task 2: x = (0,) against y = (1,): 0.
    x = [np.array([1.0, 2.0]), np.array([0.0])]
    y = [np.array([1.0, 0.0, 0.0]), np.array([1.0])]
    point, low, high = probability_of_improvement(x, y, resamples=4000)
    assert point == pytest.approx((5.5 / 6 + 0.0) / 2)
    # task 2 is always 0; task 1's resampled U/(nm) lies in [0, 1]: P ∈ [0, ½]
    assert 0.0 <= low <= point <= high <= 0.5
    # against itself a method is a coin flip, with a symmetric interval
    same = [np.array([0.1, 0.4, 0.9])]
    p, lo, hi = probability_of_improvement(same, same)
    assert p == pytest.approx(0.5) and lo < 0.5 < hi
    # complete separation: certain either way
    assert probability_of_improvement([np.array([2.0, 3.0])], [np.array([0.0, 1.0])]) == (
        1.0,
        1.0,
        1.0,
    )
    with pytest.raises(ValueError, match="tasks"):
        probability_of_improvement(x, y[:1])


def test_against_rliable_where_installed() -> None:
    metrics = pytest.importorskip("rliable.metrics")
    rng = np.random.default_rng(3)
    x, y = rng.random((5, 2)), rng.random((7, 2))  # runs × tasks
    assert interquartile_mean(x.ravel(), fractional=False) == pytest.approx(
        metrics.aggregate_iqm(x)
    )
    assert probability_of_improvement(x, y, resamples=1)[0] == pytest.approx(
        metrics.probability_of_improvement(x, y)
    )
