"""SAGG-RIAC start generation: competence, interest, splits, sampling modes, resume."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from startcurriculum.baselines.base import StartGenerator
from startcurriculum.baselines.sagg_riac import (
    MODE_GOAL,
    MODE_INTEREST,
    MODE_LOWEST,
    MODE_UNIFORM,
    Region,
    SaggRiac,
    best_cut,
    episode_competences,
    interest,
    mode_counts,
)
from startcurriculum.envs.layout import parse_layout
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch

# Walls in the middle and along a column: boxes and Gaussians often straddle them.
WALLED = """\
........
.##.###.
.#..#...
.#.##.#.
...#..#G
"""


def walled_space(continuous: bool = True) -> GridStartSpace:
    layout = parse_layout(WALLED)
    return GridStartSpace(free=layout.free, goal=layout.goal, continuous=continuous)


def open_space() -> GridStartSpace:
    return GridStartSpace(free=np.ones((5, 1), bool), goal=(4, 0), continuous=True)


def batch_from(starts: np.ndarray, finals: np.ndarray, success: np.ndarray) -> TrajectoryBatch:
    """Episodes of two recorded states each: the start, then the final state."""
    starts = np.asarray(starts, float)
    n = starts.shape[0]
    states = np.stack([starts, np.asarray(finals, float)], axis=1).reshape(2 * n, -1)
    return TrajectoryBatch(
        states=states,
        episode=np.repeat(np.arange(n), 2),
        success=np.asarray(success, bool),
        lengths=np.full(n, 2),
        starts=starts,
    )


def random_batch(gen: SaggRiac, rng: np.random.Generator, n: int = 20) -> TrajectoryBatch:
    starts = gen.sample(n, rng)
    finals = starts + rng.normal(scale=0.5, size=starts.shape)
    return batch_from(starts, finals, rng.random(n) < 0.3)


# -- competence ---------------------------------------------------------------------------
def test_competence_cases():
    goal = np.array([4.0, 0.0])
    starts = [[1, 0], [2, 0], [0, 0], [4, 0], [4, 0]]
    finals = [[3, 0], [1, 0], [3, 0], [4, 0], [3, 0]]
    success = [True, False, False, False, False]
    comp = episode_competences(batch_from(starts, finals, success), goal)
    # success 0; farther -1; closer -d_final/d_initial = -1/4; at the goal and stayed 0;
    # at the goal and moved away -1.
    np.testing.assert_allclose(comp, [0.0, -1.0, -0.25, 0.0, -1.0])
    assert not np.signbit(comp[3])


def test_competence_uses_each_episodes_last_recorded_state():
    # Episodes of unequal length: the final state is at cumsum(lengths) - 1.
    batch = TrajectoryBatch(
        states=np.array([[0, 0], [1, 0], [2, 0], [3, 0], [2, 0], [1, 0]], float),
        episode=np.array([0, 0, 0, 1, 1, 2]),
        success=np.zeros(3, bool),
        lengths=np.array([3, 2, 1]),
        starts=np.array([[0, 0], [3, 0], [1, 0]], float),
    )
    comp = episode_competences(batch, np.array([4.0, 0.0]))
    # 0 -> 2: -2/4; 3 -> 2: farther, -1; length 1 stays at its start: -3/3.
    np.testing.assert_allclose(comp, [-0.5, -1.0, -1.0])


# -- interest -----------------------------------------------------------------------------
def test_interest_on_a_hand_computed_window():
    # last 4: older half -1 + -1 = -2, newer half -0.5 + 0 = -0.5 -> |-1.5| / 4
    assert interest(np.array([0.0, 0.0, -1.0, -1.0, -0.5, 0.0]), window=4) == 0.375
    # odd count: the oldest result is dropped, same halves as above
    assert interest(np.array([-7.0, -1.0, -1.0, -0.5, 0.0]), window=5) == 0.375
    assert interest(np.full(10, -0.3), window=10) == 0.0
    assert interest(np.array([-1.0]), window=100) == 0.0
    assert interest(np.zeros(0), window=100) == 0.0


def test_mode_counts_are_exact():
    np.testing.assert_array_equal(mode_counts(50, np.array([0.7, 0.2, 0.1])), [35, 10, 5])
    np.testing.assert_array_equal(mode_counts(300, np.array([0.7, 0.2, 0.1])), [210, 60, 30])
    assert mode_counts(7, np.array([0.7, 0.2, 0.1])).sum() == 7


# -- splitting ----------------------------------------------------------------------------
def contrasting_region(rng: np.random.Generator) -> Region:
    """Left (x < 3) competence jumps from -1 to 0, right (x > 7) stays at -1; interleaved in
    time so that cuts along y mix both."""
    n = 120
    left = np.arange(n) % 2 == 0
    x = np.where(left, rng.uniform(0, 3, n), rng.uniform(7, 10, n))
    starts = np.stack([x, rng.uniform(0, 10, n)], axis=1)
    order = np.cumsum(left)  # position of each left result among the left ones
    comp = np.where(left, np.where(order > n // 4, 0.0, -1.0), -1.0)
    return Region(np.zeros(2), np.full(2, 10.0), starts, comp, received=n)


def test_best_cut_separates_contrasting_halves():
    region = contrasting_region(np.random.default_rng(3))
    axis, position = best_cut(region, cuts=50, window=200, rng=np.random.default_rng(0))
    assert axis == 0 and 3 < position < 7


def test_best_cut_none_when_all_starts_coincide():
    region = Region(np.zeros(2), np.ones(2), np.full((10, 2), 0.5), -np.ones(10), 10)
    assert best_cut(region, cuts=20, window=100, rng=np.random.default_rng(0)) is None


def test_record_splits_a_full_region_and_distributes_its_results():
    space = GridStartSpace(free=np.ones((10, 10), bool), goal=(9, 9), continuous=True)
    gen = SaggRiac(space, max_goals=100, window=200, rng=np.random.default_rng(0))
    region = contrasting_region(np.random.default_rng(3))
    starts = region.starts - 0.5  # into the space's bounds [-0.5, 9.5]
    gen.record(starts, region.competences)
    assert len(gen.regions) == 2
    left, right = gen.regions
    assert left.high[0] == right.low[0] and 2.5 < left.high[0] < 6.5
    assert left.received + right.received == 120
    assert (left.starts[:, 0] < left.high[0]).all() and (right.starts[:, 0] >= right.low[0]).all()
    assert left.interest(200) > 0.1 and right.interest(200) == 0.0
    # the children keep their results in time order
    np.testing.assert_array_equal(left.competences, region.competences[region.starts[:, 0] < 5])


def test_regions_keep_only_the_window():
    gen = SaggRiac(open_space(), max_goals=1000, window=10)
    gen.record(np.tile([[1.0, 0.0]], (25, 1)), np.linspace(-1, 0, 25))
    (region,) = gen.regions
    assert region.received == 25 and region.competences.size == 10
    np.testing.assert_allclose(region.competences, np.linspace(-1, 0, 25)[-10:])


# -- the generator --------------------------------------------------------------------------
def test_first_starts_are_in_the_goal_cell_and_updates_every_l(rng):
    space = walled_space()
    gen = SaggRiac(space, update_every=3, new_starts=20)
    assert isinstance(gen, StartGenerator) and gen.extra_steps == 0
    starts = gen.sample(30, rng)
    assert (space.cell_index(starts) == space.goal_index).all()
    assert (gen.start_modes == MODE_GOAL).all()
    assert all((gen.starts == row).all(axis=1).any() for row in starts)  # exact rows
    updates = [gen.observe(random_batch(gen, rng)) for _ in range(6)]
    assert updates == [False, False, True] * 2 and gen.updates == 2
    discrete = SaggRiac(walled_space(continuous=False), new_starts=5)
    np.testing.assert_array_equal(discrete.sample(3, rng), [[7, 0]] * 3)


@pytest.mark.parametrize("continuous", [True, False])
def test_modes_proportions_and_every_start_feasible(rng, continuous):
    space = walled_space(continuous)
    gen = SaggRiac(space, update_every=1, new_starts=50, max_goals=20, window=20, cuts=10)
    for _ in range(8):
        gen.observe(random_batch(gen, rng, n=40))
        counts = [(gen.start_modes == m).sum() for m in (MODE_INTEREST, MODE_UNIFORM, MODE_LOWEST)]
        assert counts == [35, 10, 5]
        assert space.is_feasible(gen.starts).all()
        if not continuous:
            np.testing.assert_array_equal(gen.starts, np.round(gen.starts))
    assert len(gen.regions) > 1  # splits happened, boxes now straddle walls
    assert set(gen.stats()) == {
        "sagg_regions",
        "sagg_max_interest",
        "sagg_mean_competence",
        "sagg_fallbacks",
    }


def test_interest_mode_draws_from_the_most_interesting_region_only():
    space = GridStartSpace(free=np.ones((8, 4), bool), goal=(7, 0), continuous=True)
    gen = SaggRiac(space, new_starts=100, mode_weights=(1, 0, 0))
    flat = np.tile([[1.0, 1.0]], (4, 1))
    gen.regions = [
        Region(np.array([-0.5, -0.5]), np.array([3.5, 3.5]), flat, np.full(4, -1.0), 4),
        Region(
            np.array([3.5, -0.5]),
            np.array([7.5, 3.5]),
            flat + [4, 0],
            np.array([-1, -1, 0, 0.0]),
            4,
        ),
    ]
    starts, modes = gen.propose()
    assert (modes == MODE_INTEREST).all() and (starts[:, 0] >= 3.5).all()


def test_lowest_mode_stays_near_the_lowest_competence_start():
    space = walled_space()
    gen = SaggRiac(space, new_starts=40, mode_weights=(0, 0, 1), sigma=0.02)
    starts = np.array([[0.0, 0.0], [0.0, 4.0], [5.0, 4.0]])
    gen.regions = [Region(space.low, space.high, starts, np.array([-0.2, -1.0, -0.5]), 3)]
    proposed, _ = gen.propose()
    assert np.linalg.norm(proposed - [0.0, 4.0], axis=1).max() < 1.0
    assert space.is_feasible(proposed).all() and gen.fallbacks == 0


def test_deterministic_and_state_dict_round_trip():
    def run(gen: SaggRiac, rng: np.random.Generator, iterations: int) -> list[np.ndarray]:
        out = []
        for _ in range(iterations):
            gen.observe(random_batch(gen, rng, n=30))
            out.append(gen.starts.copy())
        return out

    space = walled_space()
    settings = {"update_every": 2, "max_goals": 20, "window": 20, "cuts": 10}
    a = SaggRiac(space, rng=np.random.default_rng(5), **settings)
    b = SaggRiac(space, rng=np.random.default_rng(5), **settings)
    first, second = run(a, np.random.default_rng(1), 6), run(b, np.random.default_rng(1), 6)
    for x, y in zip(first, second, strict=True):
        np.testing.assert_array_equal(x, y)

    data_rng = np.random.default_rng(2)
    run(a, data_rng, 7)  # stops between updates, with pending episodes
    saved = pickle.loads(pickle.dumps(a.state_dict()))
    data_state = data_rng.bit_generator.state
    expected = run(a, data_rng, 6)
    resumed = SaggRiac(space, rng=np.random.default_rng(99), **settings)
    resumed.load_state_dict(saved)
    data_rng.bit_generator.state = data_state
    for x, y in zip(expected, run(resumed, data_rng, 6), strict=True):
        np.testing.assert_array_equal(x, y)
    assert resumed.updates == a.updates and len(resumed.regions) == len(a.regions)
    np.testing.assert_equal(resumed.stats(), a.stats())


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"update_every": 0}, "update_every"),
        ({"new_starts": 0}, "new_starts"),
        ({"max_goals": -1}, "max_goals"),
        ({"cuts": 2.5}, "cuts"),
        ({"window": 1}, "window"),
        ({"new_starts": True}, "new_starts"),
        ({"mode_weights": (0.7, 0.3)}, "mode_weights"),
        ({"mode_weights": (0, 0, 0)}, "mode_weights"),
        ({"mode_weights": (0.7, -0.2, 0.5)}, "mode_weights"),
        ({"mode_weights": 0.7}, "mode_weights"),
        ({"sigma": 0}, "sigma"),
        ({"sigma": float("nan")}, "sigma"),
    ],
)
def test_bad_settings_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SaggRiac(open_space(), **kwargs)


# -- other start spaces -----------------------------------------------------------------------
def test_competence_is_measured_to_the_spaces_goal_state():
    from startcurriculum.spaces import BoxStartSpace

    def feasible(states):
        return np.linalg.norm(states - [1.0, 1.0], axis=1) > 0.3

    space = BoxStartSpace([0.0, 0.0], [4.0, 2.0], feasible, cell_size=(1.0, 0.5), goal=[3.3, 1.6])
    gen = SaggRiac(space, update_every=1, new_starts=20, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(gen._goal, [3.3, 1.6])  # the point, not its cell's centre
    gen.begin()
    assert space.is_feasible(gen.starts).all()
    gen.observe(batch_from(gen.starts, gen.starts, np.zeros(20, bool)))
    assert space.is_feasible(gen.starts).all() and gen.starts.shape == (20, 2)


def test_a_finite_start_set_works_and_needs_bounds():
    from startcurriculum.spaces import FiniteStartSet

    states = np.random.default_rng(0).uniform(0.0, 1.0, size=(30, 2))
    bounded = FiniteStartSet(states, initial=[0, 1], low=[0.0, 0.0], high=[1.0, 1.0])
    gen = SaggRiac(bounded, new_starts=10, rng=np.random.default_rng(1))
    gen.begin()
    assert all(any(np.array_equal(s, states[i]) for i in (0, 1)) for s in gen.starts)
    with pytest.raises(ValueError, match="finite bounds"):
        SaggRiac(FiniteStartSet(states, initial=[0]))


def test_a_discrete_space_without_cells_is_refused():
    from startcurriculum.spaces import FiniteStartSet

    states = np.array([[0.0, 0.0], [1.0, 0.0]])
    space = FiniteStartSet(states, initial=[0], low=[0.0, 0.0], high=[1.0, 1.0], continuous=False)
    with pytest.raises(ValueError, match="needs cells"):
        SaggRiac(space)
