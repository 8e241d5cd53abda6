"""RC (Florensa et al. 2017): labelling, replay admission, Brownian walks, fallbacks, resume."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

from startcurriculum.baselines import StartGenerator, reverse_curriculum
from startcurriculum.baselines.reverse_curriculum import (
    LONG_WALK_FALLBACK,
    NO_FALLBACK,
    REPLAY_FALLBACK,
    ReverseCurriculum,
    balanced_choice,
)
from startcurriculum.envs import ContinuousMaze, DiscreteMaze, parse_layout
from startcurriculum.envs.base import StepResult, check_task
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch

# A small room with one wall cell; goal at (5, 0).
ROOM = parse_layout("......\n..#...\n.....G\n")
CORRIDOR = parse_layout("....G\n")


def episodes(starts, success) -> TrajectoryBatch:
    starts = np.asarray(starts, dtype=float)
    return TrajectoryBatch(
        states=starts.copy(),
        episode=np.arange(len(starts)),
        success=np.asarray(success, dtype=bool),
        lengths=np.ones(len(starts), dtype=int),
        starts=starts,
    )


def discrete_rc(layout=CORRIDOR, **kwargs) -> ReverseCurriculum:
    env = DiscreteMaze(layout)
    return ReverseCurriculum(env.start_space, DiscreteMaze(layout), **kwargs)


def continuous_rc(layout=ROOM, asymmetric=False, **kwargs) -> ReverseCurriculum:
    env = ContinuousMaze(layout, asymmetric=asymmetric)
    return ReverseCurriculum(
        env.start_space, ContinuousMaze(layout, asymmetric=asymmetric), **kwargs
    )


def test_is_a_start_generator():
    assert isinstance(discrete_rc(), StartGenerator)


# -- labelling ------------------------------------------------------------------------------
def test_labels_ignore_starts_seen_once_and_use_strict_thresholds():
    rc = discrete_rc(update_every=100)
    rc.set_starts([[0, 0], [1, 0], [2, 0], [3, 0], [1, 0]])  # (1, 0) twice: one state
    rc.observe(episodes([[0, 0], [1, 0], [2, 0], [3, 0], [3, 0]], [1, 1, 1, 1, 0]))
    rc.observe(episodes([[1, 0], [2, 0], [2, 0]] + [[3, 0]] * 8, [0, 1, 1] + [0] * 8))
    states, p = rc.labels()
    # (0, 0) seen once: unlabelled; (1, 0) 1/2; (2, 0) 3/3; (3, 0) 1/10
    order = np.argsort(states[:, 0])
    np.testing.assert_array_equal(states[order], [[1, 0], [2, 0], [3, 0]])
    np.testing.assert_allclose(p[order], [0.5, 1.0, 0.1])
    # 0.1 < p < 0.9 strictly: p = 0.1 and p = 1 are not good
    np.testing.assert_array_equal(rc.good_starts(), [[1, 0]])
    # low=0, high=1 (the RC code's effective 0 < p < 1): p = 0.1 now good, p = 1 still not
    rc.low, rc.high = 0.0, 1.0
    np.testing.assert_array_equal(np.sort(rc.good_starts()[:, 0]), [1, 3])


def test_a_round_admits_good_starts_and_expands_from_them():
    rc = discrete_rc(update_every=2, n_new=6, n_old=3, walk_steps=2, walk_states=40)
    rc.set_starts([[0, 0], [2, 0]])
    # (0, 0): p = 1/2, good; (2, 0): p = 0 over 3 episodes; the last one closes the window
    assert rc.observe(episodes([[0, 0], [0, 0], [2, 0], [2, 0]], [1, 0, 0, 0])) is False
    assert rc.observe(episodes([[2, 0]], [0])) is True
    assert rc.updates == 1 and rc.iteration == 2
    stats = rc.stats()
    assert stats == {
        "rc_starts": 9,
        "rc_labelled": 2,
        "rc_good": 1,
        "rc_buffer": 1,
        "rc_fallback": NO_FALLBACK,
    }
    np.testing.assert_array_equal(rc.buffer, [[0, 0]])
    assert rc.extra_steps == 40  # 20 walks × 2 steps (set_starts skipped begin's walks)
    # 6 expansion states within 2 cells of the good start (0, 0), then 3 replays of it
    assert np.all(rc.starts[:, 0] <= 2) and np.all(rc.starts[:, 1] == 0)
    assert (rc.starts == [0, 0]).all(axis=1).sum() >= 3
    # counts start over for the new set
    assert rc.labels()[0].shape[0] == 0


def test_observe_rejects_starts_that_are_not_in_the_set():
    rc = discrete_rc()
    rc.set_starts([[1, 0]])
    with pytest.raises(ValueError, match="not in RC's current start set"):
        rc.observe(episodes([[2, 0]], [1]))


# -- replay buffer --------------------------------------------------------------------------
def test_replay_admission_against_stored_and_same_round_starts():
    rc = continuous_rc(replay_distance=0.5)
    assert rc.admit([[1.0, 1.0]]).tolist() == [True]
    admitted = rc.admit(
        [
            [1.25, 1.0],  # within 0.5 of the stored (1, 1)
            [1.5, 1.0],  # exactly 0.5 from it: not *farther*, rejected
            [2.0, 1.0],  # admitted
            [2.25, 1.25],  # within 0.5 of (2, 1), admitted just before it
            [3.0, 2.0],  # admitted
            [3.0, 2.0],  # a duplicate of the previous candidate
        ]
    )
    assert admitted.tolist() == [False, False, True, False, True, False]
    np.testing.assert_array_equal(rc.buffer, [[1, 1], [2, 1], [3, 2]])


@pytest.mark.parametrize("chunk", [1 << 20, 16])
def test_replay_admission_against_a_large_buffer(chunk, monkeypatch):
    monkeypatch.setattr(reverse_curriculum, "_DISTANCE_CHUNK", chunk)  # 16: 1 stored per block
    rc = continuous_rc(replay_distance=0.1)
    grid = np.stack(np.meshgrid(np.arange(0, 5, 0.2), np.arange(0, 2, 0.2)), -1).reshape(-1, 2)
    assert rc.admit(grid).all()
    near = grid[[0, 7, 100, 180, 249]] + [0.05, -0.03]  # each within 0.1 of a stored start
    admitted = rc.admit(np.concatenate([near, [[0.1, 0.1]]]))  # 0.141 from its neighbours
    assert admitted.tolist() == [False] * 5 + [True]
    assert rc.buffer.shape == (grid.shape[0] + 1, 2)


# -- Brownian expansion ---------------------------------------------------------------------
@pytest.mark.parametrize("make", [discrete_rc, continuous_rc])
@pytest.mark.parametrize(("states", "steps", "walks"), [(1000, 20, 50), (101, 20, 6), (7, 3, 3)])
def test_expansion_yields_m_feasible_states_and_counts_every_walk_step(make, states, steps, walks):
    rc = make(layout=ROOM, walk_states=states, walk_steps=steps)
    seeds = np.array([[5.0, 0.0], [4.0, 1.0]])
    out = rc.expand(seeds)
    assert out.shape == (states, 2)
    assert rc.space.is_feasible(out).all()
    assert rc.extra_steps == walks * steps
    rc.expand(seeds, steps=4)
    assert rc.extra_steps == walks * steps + -(-states // 4) * 4


def test_expansion_with_an_explicit_generator_leaves_its_own_alone():
    rc = continuous_rc(walk_states=20, walk_steps=5)
    state = copy.deepcopy(rc.rng.bit_generator.state)
    a = rc.expand([[5.0, 0.0]], np.random.default_rng(3))
    b = rc.expand([[5.0, 0.0]], np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    assert rc.rng.bit_generator.state == state


class RecordingMaze(ContinuousMaze):
    """Records positions, velocities and actions at every step."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.positions: list[np.ndarray] = []
        self.velocities: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []

    def step(self, actions):
        self.positions.append(self.controllable)
        self.velocities.append(self.velocity)
        self.actions.append(np.array(actions))
        return super().step(actions)


@pytest.mark.parametrize("asymmetric", [False, True])
def test_walk_resets_velocity_before_every_step(asymmetric):
    space = ContinuousMaze(ROOM).start_space
    env = RecordingMaze(ROOM, asymmetric=asymmetric)
    rc = ReverseCurriculum(space, env, walk_states=200, walk_steps=10)
    traj = rc.walk(np.array([[5.0, 0.0], [1.3, 1.7]]), n_walks=20, steps=10)
    assert len(env.velocities) == 10
    assert all(np.all(v == 0.0) for v in env.velocities)
    before = np.stack(env.positions, axis=1)  # (walks, steps, 2): where each step began
    np.testing.assert_array_equal(before[:, 1:], traj[:, :-1])
    assert {tuple(p) for p in before[:, 0]} == {(5.0, 0.0), (1.3, 1.7)}
    # every walk step moves at most one cell length, hence at most one cell, per axis
    assert np.abs(traj - before).max() <= 1.0 + 1e-12
    cells = space.cell_coords(traj.reshape(-1, 2)) - space.cell_coords(before.reshape(-1, 2))
    assert np.abs(cells).max() <= 1
    # from rest a free step moves by exactly clip(action, -1, 1) (× 0.25 where ≤ 0 if
    # asymmetric); with the velocity carried over it would not
    expected = np.clip(np.stack(env.actions, axis=1), -1.0, 1.0)
    if asymmetric:
        expected = np.where(expected <= 0, 0.25 * expected, expected)
    free = np.abs(traj - before - expected).max(axis=2) < 1e-9
    assert free.mean() > 0.5  # most steps in the room are not blocked


def test_walk_from_rest_matches_a_hand_computed_step():
    space = ContinuousMaze(ROOM).start_space
    env = RecordingMaze(ROOM)
    rc = ReverseCurriculum(space, env, rng=np.random.default_rng(7))
    traj = rc.walk([[2.0, 0.0]], n_walks=1, steps=3)
    position = np.array([2.0, 0.0])
    for t, action in enumerate(env.actions):
        probe = ContinuousMaze(ROOM)
        probe.reset(position[None])
        probe.step(action)
        position = probe.controllable[0]
        np.testing.assert_array_equal(traj[0, t], position)


def test_discrete_walks_take_uniform_actions():
    rc = discrete_rc(layout=ROOM, walk_states=400, walk_steps=1)
    out = rc.expand([[3.0, 1.0]])
    # from (3, 1): up (3, 2), right (4, 1), down (3, 0), left is the wall (2, 1): stay
    cells, counts = np.unique(out, axis=0, return_counts=True)
    np.testing.assert_array_equal(cells, [[3, 0], [3, 1], [3, 2], [4, 1]])
    assert counts.min() > 60


def test_balanced_choice_spreads_walks_over_seeds(rng):
    picks = balanced_choice(3, 8, rng)
    assert sorted(np.bincount(picks).tolist()) == [2, 3, 3]
    assert len(set(balanced_choice(10, 10, rng).tolist())) == 10


# -- initialisation and sampling ------------------------------------------------------------
def test_begin_makes_n_new_starts_from_two_expansions_near_the_goal(rng):
    rc = continuous_rc(walk_states=100, walk_steps=5, n_new=30)
    starts = rc.sample(500, rng)
    assert rc.starts.shape == (30, 2)
    assert rc.extra_steps == 2 * 100  # two expansions of 20 walks × 5 steps
    # within two walks (10 steps of ≤ 1 cell) of the goal cell
    assert np.all(np.abs(starts - [5.0, 0.0]) <= 10.5 + 1e-9)
    rows = {r.tobytes() for r in rc.starts}
    assert all(r.tobytes() in rows for r in starts)


@pytest.mark.parametrize(
    ("make", "kwargs"),
    [(discrete_rc, {}), (continuous_rc, {}), (continuous_rc, {"asymmetric": True})],
)
def test_every_sampled_start_is_feasible(make, kwargs, rng):
    rc = make(layout=ROOM, update_every=2, walk_states=200, walk_steps=5, **kwargs)
    for _ in range(12):
        starts = rc.sample(40, rng)
        assert rc.space.is_feasible(starts).all()
        rc.observe(episodes(starts, rng.random(40) < 0.5))
    assert rc.updates == 6


# -- fallbacks ------------------------------------------------------------------------------
def test_replay_fallback_when_mostly_failing():
    rc = discrete_rc(layout=ROOM, update_every=1, n_new=4, n_old=2)
    rc.admit([[0.0, 0.0], [1.0, 2.0], [4.0, 2.0]])
    rc.set_starts([[3.0, 1.0]])
    steps = rc.extra_steps
    rc.observe(episodes([[3.0, 1.0]] * 3, [0, 0, 0]))
    assert rc.stats()["rc_fallback"] == REPLAY_FALLBACK and rc.stats()["rc_good"] == 0
    assert rc.starts.shape == (6, 2)
    # all 3 stored starts, each twice: N_new + N_old = 6 replays, no walks
    cells, counts = np.unique(rc.starts, axis=0, return_counts=True)
    np.testing.assert_array_equal(cells, [[0, 0], [1, 2], [4, 2]])
    assert counts.tolist() == [2, 2, 2] and rc.extra_steps == steps


def test_replay_fallback_with_an_empty_buffer_keeps_the_previous_starts():
    rc = discrete_rc(layout=ROOM, update_every=1)
    rc.set_starts([[3.0, 1.0], [0.0, 0.0]])
    rc.observe(episodes([[3.0, 1.0], [0.0, 0.0], [0.0, 0.0]], [0, 0, 0]))
    assert rc.stats()["rc_fallback"] == REPLAY_FALLBACK
    np.testing.assert_array_equal(rc.starts, [[3.0, 1.0], [0.0, 0.0]])
    assert rc.buffer.shape == (0, 2)


def test_long_walk_fallback_when_mostly_succeeding():
    rc = continuous_rc(update_every=1, n_new=5, n_old=3, walk_steps=4, walk_states=100)
    rc.set_starts([[4.0, 0.0]])
    # one start seen twice with p = 1: too easy; a start seen once (p undefined) is ignored
    rc.observe(episodes([[4.0, 0.0]] * 2, [1, 1]))
    assert rc.stats()["rc_fallback"] == LONG_WALK_FALLBACK
    assert rc.starts.shape == (8, 2) and rc.space.is_feasible(rc.starts).all()
    # ⌈100 / 40⌉ = 3 walks of 10 × T_B = 40 steps
    assert rc.extra_steps == 3 * 40
    assert rc.buffer.shape == (0, 2)


def test_no_episodes_count_as_failing():
    rc = discrete_rc(update_every=1)
    rc.set_starts([[1.0, 0.0]])
    rc.observe(episodes(np.empty((0, 2)), np.empty(0, bool)))
    assert rc.stats()["rc_fallback"] == REPLAY_FALLBACK


# -- resume ---------------------------------------------------------------------------------
def run(rc: ReverseCurriculum, rng: np.random.Generator, iterations: int) -> list[np.ndarray]:
    out = []
    for _ in range(iterations):
        starts = rc.sample(30, rng)
        out.append(starts)
        rc.observe(episodes(starts, starts[:, 0] + rng.random(30) * 4 > 5))
    return out


def test_state_dict_round_trip_gives_identical_samples():
    rc = continuous_rc(update_every=2, walk_states=200, walk_steps=5, rng=np.random.default_rng(1))
    loop = np.random.default_rng(2)
    run(rc, loop, 5)  # mid-window: counts of an unfinished window must survive too
    state = copy.deepcopy(rc.state_dict())
    loop_state = copy.deepcopy(loop.bit_generator.state)
    expected = run(rc, loop, 8)

    resumed = continuous_rc(update_every=2, walk_states=200, walk_steps=5)
    resumed.load_state_dict(state)
    loop.bit_generator.state = loop_state
    got = run(resumed, loop, 8)
    for a, b in zip(expected, got, strict=True):
        np.testing.assert_array_equal(a, b)
    assert resumed.state_dict().keys() == rc.state_dict().keys()
    assert resumed.extra_steps == rc.extra_steps and resumed.updates == rc.updates
    np.testing.assert_array_equal(resumed.buffer, rc.buffer)
    assert resumed.stats() == rc.stats()


# -- settings -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_new": 0}, "n_new"),
        ({"n_old": -1}, "n_old"),
        ({"walk_steps": 0}, "walk_steps"),
        ({"walk_states": 0}, "walk_states"),
        ({"update_every": 0}, "update_every"),
        ({"n_new": 2.5}, "integer"),
        ({"low": 0.5, "high": 0.5}, "0 <= low < high <= 1"),
        ({"low": -0.1}, "0 <= low < high <= 1"),
        ({"high": 1.5}, "0 <= low < high <= 1"),
        ({"low": float("nan")}, "finite"),
        ({"replay_distance": -0.1}, "replay_distance"),
    ],
)
def test_bad_settings_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        discrete_rc(**kwargs)


def test_bad_walk_env_and_seeds_raise():
    space = DiscreteMaze(CORRIDOR).start_space
    with pytest.raises(ValueError, match="walk_env"):
        ReverseCurriculum(space, object())
    with pytest.raises(ValueError, match="same maze"):
        ReverseCurriculum(space, DiscreteMaze(ROOM))
    rc = discrete_rc()
    with pytest.raises(ValueError, match="seeds"):
        rc.expand(np.empty((0, 2)))
    with pytest.raises(ValueError, match="not feasible"):
        rc.set_starts([[7.0, 0.0]])


# -- a task of our own: walks that keep their velocity ----------------------------------------
class Glider:
    """A 1-D VectorTask on [0, 10] whose velocity carries over between steps.

    ``v ← v + a``, ``x ← x + 0.1·v``; leaving [1, 9] terminates the episode (beyond 9: a
    success, below 1: a failure), the position clipped onto [0, 10]. Actions are one real
    number each (a Box in the task's own units). Records every action it is given.
    """

    horizon = 20
    horizon_is_terminal = False

    def __init__(self, walk_resets_state=False, space=None):
        self.walk_resets_state = walk_resets_state
        self.start_space = space or GridStartSpace.from_bounds([0.0], [10.0], [10])
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float32)
        self.x = np.zeros(0)
        self.v = np.zeros(0)
        self.actions: list[np.ndarray] = []
        self.resets = 0

    @property
    def controllable(self):
        return self.x[:, None].copy()

    def _obs(self):
        return np.stack([self.x, self.v], axis=1).astype(np.float32)

    def reset(self, starts):
        self.resets += 1
        self.x = np.asarray(starts, dtype=float)[:, 0].copy()
        self.v = np.zeros_like(self.x)
        return self._obs()

    def reset_some(self, index, starts):
        self.x[index] = np.asarray(starts, dtype=float)[:, 0]
        self.v[index] = 0.0
        return self._obs()[index]

    def start_coordinates(self, obs):
        return np.asarray(obs, dtype=float)[:, :1]

    def step(self, actions):
        actions = np.asarray(actions, dtype=float).reshape(-1)
        self.actions.append(actions.copy())
        self.v = self.v + actions
        self.x = np.clip(self.x + 0.1 * self.v, 0.0, 10.0)
        success = self.x > 9.0
        terminated = success | (self.x < 1.0)
        return StepResult(self._obs(), success.astype(np.float32), terminated, success)


def glider_path(seed: float, actions: list[float], resets: bool) -> list[float]:
    """The positions a walk from ``seed`` visits, by hand."""
    x, v, out = seed, 0.0, []
    for a in actions:
        v = (0.0 if resets else v) + a
        x = min(max(x + 0.1 * v, 0.0), 10.0)
        out.append(x)
    return out


def test_the_glider_is_a_task():
    assert check_task(Glider()) is not None


@pytest.mark.parametrize("resets", [False, True])
def test_walks_follow_walk_resets_state(resets):
    env = Glider(walk_resets_state=resets)
    rc = ReverseCurriculum(env.start_space, env, rng=np.random.default_rng(3))
    seeds = np.array([[5.0], [4.0]])
    traj = rc.walk(seeds, n_walks=40, steps=8)
    assert traj.shape == (40, 8, 1)
    # one reset per step, or one for the whole walk
    assert env.resets == (8 if resets else 1)
    actions = np.stack(env.actions, axis=1)  # (walks, steps): 𝒩(0, 1) in the task's units
    assert actions.std() > 0.5
    for w in range(40):
        # the seed of walk w: where its first step came from, one of the two
        first = traj[w, 0, 0] - 0.1 * actions[w, 0]
        seed = min(seeds[:, 0], key=lambda s: abs(s - first))
        expected = glider_path(seed, actions[w].tolist(), resets)
        if resets:
            np.testing.assert_allclose(traj[w, :, 0], expected)
            continue
        failed = [x < 1.0 for x in expected]  # through a success (x > 9) the walk goes on
        stop = failed.index(True) if any(failed) else len(expected) - 1
        # up to the failing step the dynamics ran on; after it, no states
        np.testing.assert_allclose(traj[w, : stop + 1, 0], expected[: stop + 1])
        assert np.isnan(traj[w, stop + 1 :]).all()
    if resets:
        assert rc.extra_steps == 40 * 8
    else:
        assert rc.extra_steps == int(np.isfinite(traj[:, :, 0]).sum())


def test_velocity_carries_over_without_resets():
    # Constant actions make the difference plain: from rest, a walk that keeps its velocity
    # moves 0.1·(1 + 2 + …) instead of 0.1 per step.
    class Constant(Glider):
        def step(self, actions):
            return super().step(np.full(np.shape(actions), 0.5))

    for resets, expected in ((True, [5.05, 5.1, 5.15]), (False, [5.05, 5.15, 5.3])):
        env = Constant(walk_resets_state=resets)
        rc = ReverseCurriculum(env.start_space, env)
        np.testing.assert_allclose(rc.walk([[5.0]], 1, 3)[0, :, 0], expected)


def test_expansion_drops_the_states_after_a_termination():
    env = Glider(walk_resets_state=False)
    rc = ReverseCurriculum(env.start_space, env, walk_states=300, walk_steps=20)
    # seeds near the failure edge: many walks end early, and only their states count
    out = rc.expand([[1.2], [8.8]])
    assert out.shape == (300, 1) and np.isfinite(out).all()
    assert rc.space.is_feasible(out).all()
    assert rc.extra_steps < -(-300 // 20) * 20 * 2  # walks cut short cost fewer steps


# -- initial starts -----------------------------------------------------------------------------
def test_begin_seeds_from_every_initial_cell():
    space = GridStartSpace.from_bounds(
        [0.0], [10.0], [10], initial_cells=np.array([[1], [8]])
    )  # cells [1, 2) and [8, 9)
    env = Glider(walk_resets_state=True, space=space)
    rc = ReverseCurriculum(space, env, walk_states=200, walk_steps=1, rng=np.random.default_rng(0))
    seeds = rc._initial_seeds()
    assert seeds.shape == (200, 1)
    np.testing.assert_array_equal(np.unique(space.cell_index(seeds)), [1, 8])
    rc.begin()
    near = np.minimum(np.abs(rc.starts[:, 0] - 1.5), np.abs(rc.starts[:, 0] - 8.5))
    assert near.max() < 2.0  # two one-step expansions stay near the seeds


def test_initial_seeds_replay_the_goal_seeding_of_the_mazes():
    # One initial cell (the goal): the draws of the old goal-cell seeding, number for number.
    rc = continuous_rc(walk_states=100, walk_steps=5, rng=np.random.default_rng(4))
    space = rc.space
    old = space.sample_in_cells(np.full(20, space.goal_index), np.random.default_rng(4))
    np.testing.assert_array_equal(rc._initial_seeds(), old)


# -- the labelling and composition API (used by ASP-RC) -----------------------------------------
def test_label_admit_good_and_compose_make_a_round_by_hand():
    rc = discrete_rc(layout=ROOM, update_every=100, n_new=4, n_old=2, walk_states=40)
    rc.set_starts([[0.0, 0.0], [3.0, 1.0], [4.0, 2.0]])
    rc.label(episodes([[0, 0], [0, 0], [3, 1], [3, 1], [4, 2]], [1, 0, 1, 1, 0]))
    assert rc.iteration == 0 and rc.updates == 0  # labelling alone is no round
    np.testing.assert_array_equal(rc.good_starts(), [[0, 0]])
    good = rc.admit_good()
    np.testing.assert_array_equal(good, [[0, 0]])
    np.testing.assert_array_equal(rc.buffer, [[0, 0]])
    assert (rc.stats()["rc_labelled"], rc.stats()["rc_good"]) == (2, 1)
    # compose: N_new of the new states (each once: 4 of 4), then N_old from the buffer
    new = np.array([[1.0, 0.0], [2.0, 0.0], [1.0, 2.0], [5.0, 2.0]])
    state = copy.deepcopy(rc.rng.bit_generator.state)
    composed = rc.compose(new)
    np.testing.assert_array_equal(np.sort(composed[:4], axis=0), np.sort(new, axis=0))
    np.testing.assert_array_equal(composed[4:], [[0, 0], [0, 0]])
    # the draws: balanced_choice over the new states, then over the buffer, from RC's rng
    replay = np.random.default_rng()
    replay.bit_generator.state = state
    first = balanced_choice(4, 4, replay)
    np.testing.assert_array_equal(composed[:4], new[first])
    # next_start_set installs a composed set with fresh counts
    installed = rc.next_start_set(new)
    assert installed.shape == (6, 2) and rc.labels()[0].shape == (0, 2)
    np.testing.assert_array_equal(rc.starts, installed)
    with pytest.raises(ValueError, match="not feasible"):
        rc.next_start_set([[2.0, 1.0]])  # the wall


def test_observe_is_label_plus_a_round_every_l():
    a = continuous_rc(update_every=2, walk_states=60, walk_steps=5, rng=np.random.default_rng(1))
    b = continuous_rc(update_every=2, walk_states=60, walk_steps=5, rng=np.random.default_rng(1))
    loop_a, loop_b = np.random.default_rng(2), np.random.default_rng(2)
    for i in range(4):
        sa, sb = a.sample(20, loop_a), b.sample(20, loop_b)
        np.testing.assert_array_equal(sa, sb)
        won = sa[:, 0] + loop_a.random(20) * 4 > 5
        loop_b.random(20)
        a.observe(episodes(sa, won))
        b.label(episodes(sb, won))
        if i % 2:
            b._update()  # the round observe() makes every l = 2 iterations
        np.testing.assert_array_equal(a.starts, b.starts)
    np.testing.assert_array_equal(a.buffer, b.buffer)
