"""Algorithm 1's bookkeeping: initial starts, update cadence, TPG's previous map, resume."""

from __future__ import annotations

import numpy as np
import pytest

from startcurriculum import (
    GroundTruthMap,
    PerformanceMap,
    SpatialGradient,
    StartCurriculum,
    TemporalGain,
    Uniform,
)
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch


def corridor(n=5, continuous=False) -> GridStartSpace:
    return GridStartSpace(free=np.ones((n, 1), bool), goal=(n - 1, 0), continuous=continuous)


def walled_corridor() -> GridStartSpace:
    """5 cells in a row, the goal at the end, a wall in cell 1: uniform is 1/4 on 0, 2, 3, 4."""
    free = np.ones((5, 1), bool)
    free[1, 0] = False
    return GridStartSpace(free=free, goal=(4, 0))


def episodes(cells: list[int], success: list[bool]) -> TrajectoryBatch:
    states = np.array([[c, 0] for c in cells], float)
    return TrajectoryBatch(
        states=states,
        episode=np.arange(len(cells)),
        success=np.array(success),
        lengths=np.ones(len(cells), int),
        starts=states,
    )


def test_first_starts_are_the_goal_and_updates_every_l(rng):
    space = corridor()
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=3)
    np.testing.assert_array_equal(curriculum.sample(4, rng), [[4, 0]] * 4)
    data = episodes([3, 4], [True, True])
    assert [curriculum.observe(data) for _ in range(6)] == [False, False, True] * 2
    # J = [0, 0, 0, 1, 1]: central differences ½(1 − 0) at cells 2 and 3, one-sided 0 at 4
    p = curriculum.probabilities[:, 0]
    np.testing.assert_allclose(p, [0, 0, 0.5, 0.5, 0])


def test_continuous_goal_starts_are_inside_the_goal_cell(rng):
    space = corridor(continuous=True)
    curriculum = StartCurriculum(space, PerformanceMap(space), Uniform())
    starts = curriculum.sample(100, rng)
    assert np.all(np.abs(starts - [4, 0]) <= 0.5) and starts[:, 0].std() > 0.1


def test_ground_truth_fits_before_first_iteration(rng):
    space = corridor()
    calls = []

    def rollout(starts):
        calls.append(len(starts))
        return episodes(list(starts[:, 0].astype(int)), list(starts[:, 0] >= 3))

    truth = GroundTruthMap(space, rollout, rollouts_per_cell=2)
    curriculum = StartCurriculum(space, truth, SpatialGradient(), update_every=2)
    starts = curriculum.sample(200, rng)
    assert calls == [10]
    assert set(starts[:, 0].astype(int)) == {2, 3}  # the frontier of J = [0, 0, 0, 1, 1]


def test_temporal_gain_sees_previous_map(rng):
    space = corridor(3)
    pmm = PerformanceMap(space)
    curriculum = StartCurriculum(space, pmm, TemporalGain(temperature=0.1), update_every=1)
    curriculum.observe(episodes([2], [True]))  # J = [0, 0, 1], previous zeros
    np.testing.assert_allclose(curriculum.probabilities[:, 0], [0, 0, 1])
    curriculum.observe(episodes([1, 2], [True, False]))  # J = [0, 1, 0], gain [0, 1, -1]
    np.testing.assert_allclose(curriculum.previous[:, 0], [0, 0, 1])
    np.testing.assert_allclose(curriculum.probabilities[:, 0], [0, 1, 0])


def test_state_dict_resumes_identically():
    space = corridor(6)
    data = episodes([4, 5, 3], [True, True, False])

    def fresh():
        return StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=2)

    a = fresh()
    for _ in range(3):
        a.observe(data)
    b = fresh()
    b.load_state_dict(a.state_dict())
    rng_a, rng_b = np.random.default_rng(1), np.random.default_rng(1)
    for _ in range(3):
        a.observe(data)
        b.observe(data)
        np.testing.assert_array_equal(a.sample(50, rng_a), b.sample(50, rng_b))
    assert a.stats() == b.stats()


def test_bad_settings():
    space = corridor()
    with pytest.raises(ValueError):
        StartCurriculum(space, PerformanceMap(space), Uniform(), update_every=0)


def test_a_uniform_share_mixes_uniform_starts_into_every_distribution(rng):
    """p = (1 − ε)·p_selector + ε·uniform over the free cells, before and after an update;
    ε = 0 leaves the paper's distribution exactly as it was."""
    space = walled_corridor()  # a wall: the uniform part lies over the 4 free cells
    mixed = StartCurriculum(
        space, PerformanceMap(space), SpatialGradient(), update_every=1, uniform_share=0.4
    )
    plain = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=1)
    u = np.array([0.25, 0, 0.25, 0.25, 0.25])
    np.testing.assert_allclose(mixed.probabilities[:, 0], 0.6 * np.array([0, 0, 0, 0, 1]) + 0.4 * u)
    for curriculum in (mixed, plain):
        curriculum.observe(episodes([3, 4], [True, True]))
    np.testing.assert_allclose(mixed.probabilities[:, 0], 0.6 * plain.probabilities[:, 0] + 0.4 * u)
    starts = mixed.sample(4000, rng)[:, 0]
    assert not np.any(starts == 1)  # never a wall
    observed = np.bincount(starts.astype(int), minlength=5) / starts.size
    np.testing.assert_allclose(observed, mixed.probabilities[:, 0], atol=0.03)
    distribution = mixed.distribution()
    assert distribution.kind == "cells"
    np.testing.assert_allclose(distribution.probabilities, mixed.probabilities.ravel())
    with pytest.raises(ValueError, match=r"uniform_share \(ε\) must be a number in \[0, 1\]"):
        StartCurriculum(space, PerformanceMap(space), Uniform(), uniform_share=1.5)


def test_an_adaptive_share_follows_the_estimated_success_from_uniform_starts(rng):
    """ε = the mean of Ĵ over the free cells at each update, 0 before the first: the
    selector's starts alone while nothing is solved, uniform ones as the solved part grows."""
    space = walled_corridor()
    free = space.free
    adaptive = StartCurriculum(
        space, PerformanceMap(space), SpatialGradient(), update_every=1, uniform_share="adaptive"
    )
    plain = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=1)
    assert adaptive.share() == 0.0
    np.testing.assert_array_equal(adaptive.probabilities, plain.probabilities)  # initial cells
    for curriculum in (adaptive, plain):  # cell 3 solved, cell 2 failed: Ĵ = (0, ·, 0, 1, 0)
        curriculum.observe(episodes([3, 2], [True, False]))
    share = adaptive.share()
    assert share == pytest.approx(adaptive.values[free].mean()) and 0.0 < share < 1.0
    assert share == adaptive.stats()["pm_mean"]
    u = np.array([0.25, 0, 0.25, 0.25, 0.25])
    np.testing.assert_allclose(
        adaptive.probabilities[:, 0], (1 - share) * plain.probabilities[:, 0] + share * u
    )
    # resumed from its state, it draws what it would have
    again = StartCurriculum(
        space, PerformanceMap(space), SpatialGradient(), update_every=1, uniform_share="adaptive"
    )
    again.load_state_dict(adaptive.state_dict())
    assert again.share() == share
    batch = episodes([2, 0], [True, True])
    for curriculum in (adaptive, again):
        curriculum.observe(batch)  # the next update recomputes ε from the restored map
    np.testing.assert_array_equal(again.probabilities, adaptive.probabilities)
    assert again.share() == adaptive.share() > share
    np.testing.assert_array_equal(
        again.sample(50, np.random.default_rng(3)), adaptive.sample(50, np.random.default_rng(3))
    )
    with pytest.raises(ValueError, match="or 'adaptive', got 'often'"):
        StartCurriculum(space, PerformanceMap(space), Uniform(), uniform_share="often")


def test_uniform_initial_starts_cover_the_free_cells_until_the_first_update(rng):
    """initial_starts="uniform": the first l iterations draw over the free cells (never a
    wall), not the goal cell; from the first update on the selector's map decides, exactly as
    with the space's initial starts given the same data."""
    space = walled_corridor()
    uniform = StartCurriculum(
        space, PerformanceMap(space), SpatialGradient(), update_every=2, initial_starts="uniform"
    )
    plain = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=2)
    np.testing.assert_allclose(uniform.probabilities[:, 0], [0.25, 0, 0.25, 0.25, 0.25])
    starts = uniform.sample(4000, rng)[:, 0]
    assert not np.any(starts == 1)
    assert set(np.unique(starts)) == {0, 2, 3, 4}
    assert uniform.distribution().kind == "cells"
    batch = episodes([3, 2], [True, False])
    for curriculum in (uniform, plain):
        curriculum.observe(batch)
    np.testing.assert_allclose(uniform.probabilities[:, 0], [0.25, 0, 0.25, 0.25, 0.25])
    for curriculum in (uniform, plain):
        curriculum.observe(batch)  # the first update
    np.testing.assert_array_equal(uniform.probabilities, plain.probabilities)
    with pytest.raises(ValueError, match="initial_starts must be one of space, uniform"):
        StartCurriculum(space, PerformanceMap(space), Uniform(), initial_starts="goal")


def test_uniform_initial_starts_without_cells_are_drawn_over_the_feasible_starts(rng):
    pytest.importorskip("torch")
    from startcurriculum.performance.network import StartValueNetwork
    from startcurriculum.spaces import FiniteStartSet

    space = FiniteStartSet(np.arange(100, dtype=float).reshape(-1, 1), initial=[0])
    curriculum = StartCurriculum(
        space, StartValueNetwork(space), SpatialGradient(), initial_starts="uniform"
    )
    distribution = curriculum.distribution()
    assert (distribution.kind, distribution.uniform_share) == ("initial", 1.0)
    assert abs(np.mean(curriculum.sample(5000, rng)[:, 0] != 0) - 0.99) < 0.01


def test_a_uniform_share_before_the_first_update_without_cells(rng):
    """On a space without cells the first starts are the initial ones, except a share ε
    drawn uniformly over the feasible starts — in this process and in a sub-environment."""
    pytest.importorskip("torch")
    from startcurriculum.performance.network import StartValueNetwork
    from startcurriculum.spaces import FiniteStartSet

    space = FiniteStartSet(np.arange(100, dtype=float).reshape(-1, 1), initial=[0])
    curriculum = StartCurriculum(
        space, StartValueNetwork(space), SpatialGradient(), uniform_share=0.3
    )
    # a uniform draw lands on the initial state 1 time in 100
    assert abs(np.mean(curriculum.sample(5000, rng)[:, 0] != 0) - 0.297) < 0.03
    distribution = curriculum.distribution()
    assert (distribution.kind, distribution.uniform_share) == ("initial", 0.3)
    assert abs(np.mean(distribution.sample(5000, space, rng)[:, 0] != 0) - 0.297) < 0.03
    plain = StartCurriculum(space, StartValueNetwork(space), SpatialGradient())
    np.testing.assert_array_equal(plain.sample(50, rng), np.zeros((50, 1)))
