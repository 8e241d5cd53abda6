"""The seams beyond the two mazes: start spaces, the task protocol, episodes in and starts out,
a task in one file (tests/chain_task.py), trained through the public API and the CLI."""

from __future__ import annotations

import csv
import dataclasses
import json
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import chain_task
from startcurriculum import (
    BoxStartSpace,
    EpisodeRecorder,
    FiniteStartSet,
    GridStartSpace,
    PerformanceMap,
    SpatialGradient,
    StartCurriculum,
    StartQueue,
    StartQueues,
    StartSpace,
    TrajectoryBatch,
    UserError,
    check_batch,
)
from startcurriculum.envs import TaskEnv, VectorTask, check_task, make_task, start_space_of
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.train import train
from startcurriculum.rl.config import TRPOConfig


# -- start spaces -----------------------------------------------------------------------------
def test_a_3d_grid_with_per_axis_cells():
    space = GridStartSpace.from_bounds([0, 0, -1], [2, 1, 1], cells=[4, 2, 1])
    assert space.shape == (4, 2, 1) and space.dim == 3
    np.testing.assert_allclose(space.sizes, [0.5, 0.5, 2.0])
    np.testing.assert_allclose(space.low, [0, 0, -1])
    np.testing.assert_allclose(space.high, [2, 1, 1])
    # (1.3, 0.2, 0.9): x cell floor(1.3/0.5) = 2, y cell 0, z cell 0 → flat 2·2 + 0 = 4
    assert space.cell_index(np.array([[1.3, 0.2, 0.9]]))[0] == 4
    np.testing.assert_allclose(space.cell_center(np.array([4])), [[1.25, 0.25, 0.0]])
    assert space.cell_index(np.array([[2.1, 0.2, 0.0]]))[0] == -1
    rng = np.random.default_rng(0)
    inside = space.sample_in_cells(np.full(200, 4), rng)
    assert np.all(space.cell_index(inside) == 4)
    assert isinstance(space, StartSpace)


def test_initial_cells_and_evaluation_starts_of_a_grid():
    free = np.ones((3, 3), bool)
    free[1, 1] = False
    space = GridStartSpace(free=free, goal=(2, 2), initial_cells=[[2, 1], [1, 2]], continuous=True)
    p = space.initial_probabilities()
    assert p[2, 1] == p[1, 2] == 0.5 and p.sum() == 1.0
    starts = space.sample_initial(400, np.random.default_rng(1))
    cells = set(space.cell_index(starts).tolist())
    assert cells == {7, 5}  # (2, 1) → 2·3 + 1, (1, 2) → 1·3 + 2
    evaluation = space.evaluation_starts(2, np.random.default_rng(0))
    assert evaluation.shape == (16, 2)  # 8 free cells × 2
    np.testing.assert_array_equal(evaluation, space.evaluation_starts(2, np.random.default_rng(0)))
    with pytest.raises(UserError, match="initial cells"):
        GridStartSpace(free=free, goal=(2, 2), initial_cells=[[1, 1]])


def test_a_map_model_refuses_a_space_without_cells_or_too_many():
    finite = FiniteStartSet(states=np.zeros((5, 7)), initial=[0])
    with pytest.raises(UserError, match="use a network PM model"):
        PerformanceMap(finite)
    # 20 bins per joint of a 7-D arm: 1.28·10⁹ cells, refused before anything is allocated
    with pytest.raises(UserError, match=r"1\.28e\+09 cells, over the limit"):
        BoxStartSpace([0] * 7, [1] * 7, lambda s: np.ones(len(s), bool), 0.05, [0.5] * 7)
    bigger = GridStartSpace(free=np.ones((10,) * 7 + (2,), bool), goal=(0,) * 8)
    with pytest.raises(UserError, match=r"2e\+07 cells exceeds the map limit"):
        PerformanceMap(bigger)


def _disc_free(states: np.ndarray) -> np.ndarray:
    """Feasible: outside the disc of radius 1 around (2, 2)."""
    return np.linalg.norm(states - 2.0, axis=1) > 1.0


def test_a_box_with_a_feasibility_function():
    space = BoxStartSpace([0, 0], [4, 4], _disc_free, cell_size=0.5, goal=[3.75, 0.25])
    assert space.shape == (8, 8)
    assert space.goal == (7, 0) and space.goal_state.tolist() == [3.75, 0.25]
    # the cell centred at (2.25, 2.25) lies in the disc; (0.25, 0.25) does not
    assert not space.free[4, 4] and space.free[0, 0]
    rng = np.random.default_rng(0)
    uniform = space.sample_uniform(500, rng)
    assert _disc_free(uniform).all() and space.contains(uniform).all()
    # a cell whose centre is free but whose corner touches the disc: draws stay feasible
    cell = int(np.ravel_multi_index((2, 5), space.shape))  # centre (1.25, 2.75)
    drawn = space.sample_in_cells(np.full(300, cell), rng)
    assert _disc_free(drawn).all() and np.all(space.cell_index(drawn) == cell)
    with pytest.raises(UserError, match="infeasible"):
        space.check_start([2.0, 2.2])
    with pytest.raises(UserError, match="outside the box"):
        space.check_start([5.0, 1.0])
    assert isinstance(PerformanceMap(space).values, np.ndarray)


def test_a_finite_start_set():
    rng = np.random.default_rng(0)
    states = rng.uniform(-1, 1, size=(50, 7))
    space = FiniteStartSet(states=states, initial=[3, 4], low=-np.ones(7), high=np.ones(7))
    drawn = space.sample_uniform(100, rng)
    rows = {tuple(r) for r in states}
    assert all(tuple(r) in rows for r in drawn)
    initial = space.sample_initial(50, rng)
    assert {tuple(r) for r in initial} <= {tuple(states[3]), tuple(states[4])}
    evaluation = space.evaluation_starts(1, np.random.default_rng(5))
    assert evaluation.shape == (50, 7)  # evaluation_size 100 > 50 states: all of them
    small = FiniteStartSet(states=states, initial=[0], evaluation_size=10)
    first = small.evaluation_starts(2, np.random.default_rng(5))
    assert first.shape == (20, 7)
    np.testing.assert_array_equal(first, small.evaluation_starts(2, np.random.default_rng(5)))
    with pytest.raises(UserError, match="not a feasible start"):
        space.check_start(np.full(7, 2.0))
    with pytest.raises(UserError, match="indices"):
        FiniteStartSet(states=states, initial=[50])
    assert space.cells is None and isinstance(space, StartSpace)


class _CountingStore:
    """A ProbeStore in memory that counts what it was asked."""

    def __init__(self, table=None):
        self.table, self.saved = table, []

    def load(self, delta, states):
        return self.table

    def save(self, delta, states, table):
        self.saved.append((delta, table.copy()))


def test_a_finite_sets_probe_verdicts_are_the_constraints_each_row_checked_once():
    from startcurriculum.selection.probes import probe_states

    rng = np.random.default_rng(1)
    states = rng.uniform(-1, 1, size=(40, 3))
    checked = []

    def constraint(x):  # a ball of radius 1.2 inside the box: some probes fall outside
        checked.append(x.shape[0])
        return (x**2).sum(axis=1) < 1.44

    space = FiniteStartSet(
        states=states, initial=[0], low=-np.ones(3), high=np.ones(3), feasible=constraint
    )
    candidates = np.concatenate([states[[5, 9, 5, 30]], [[0.1, 0.2, 0.3]]])  # 4 rows, 1 not
    expected = space.is_feasible(probe_states(candidates, 0.25))
    assert 0 < expected.sum() < expected.shape[0]
    checked.clear()
    np.testing.assert_array_equal(space.probe_feasibility(candidates, 0.25), expected)
    # the stranger's 6 probes, then the 3 distinct rows' 18; a second look checks only the
    # stranger again, and another Δ is a table of its own
    assert sum(checked) <= 6 + 18
    checked.clear()
    np.testing.assert_array_equal(space.probe_feasibility(candidates, 0.25), expected)
    assert sum(checked) <= 6
    other = space.probe_feasibility(states[[5]], 0.5)
    np.testing.assert_array_equal(other, space.is_feasible(probe_states(states[[5]], 0.5)))
    table = space.probe_table(0.25)
    assert table.shape == (40, 6)
    np.testing.assert_array_equal(table.ravel(), space.is_feasible(probe_states(states, 0.25)))

    # with a store: a table it cannot give is computed whole and saved, one it gives is used
    store = _CountingStore()
    stored = FiniteStartSet(
        states=states, initial=[0], low=-np.ones(3), high=np.ones(3), feasible=constraint,
        probe_store=store,
    )  # fmt: skip
    np.testing.assert_array_equal(stored.probe_feasibility(candidates, 0.25), expected)
    assert len(store.saved) == 1 and store.saved[0][0] == 0.25
    np.testing.assert_array_equal(store.saved[0][1], table)
    flipped = _CountingStore(~table)
    liar = FiniteStartSet(
        states=states, initial=[0], low=-np.ones(3), high=np.ones(3), feasible=constraint,
        probe_store=flipped,
    )  # fmt: skip
    np.testing.assert_array_equal(liar.probe_feasibility(states[[2]], 0.25), ~table[2])
    assert flipped.saved == []


def test_sg_on_a_finite_set_scores_the_same_with_the_probe_table():
    from startcurriculum.selection import probe_gradient_norm

    rng = np.random.default_rng(2)
    states = rng.uniform(-1, 1, size=(60, 3))
    space = FiniteStartSet(
        states=states, initial=[0], low=-np.ones(3), high=np.ones(3),
        feasible=lambda x: (x**2).sum(axis=1) < 1.44,
    )  # fmt: skip
    candidates = space.sample_uniform(30, rng)
    values = np.cos(candidates).sum(axis=1)

    def predict(x):
        return np.cos(x).sum(axis=1)

    plain = probe_gradient_norm(predict, candidates, values, 0.2, space.is_feasible)
    tabled = probe_gradient_norm(
        predict, candidates, values, 0.2, space.is_feasible,
        probe_feasible=space.probe_feasibility,
    )  # fmt: skip
    np.testing.assert_array_equal(plain, tabled)


def test_a_curriculum_over_a_finite_set_with_a_network_model():
    pytest.importorskip("torch")
    from startcurriculum.performance.network import StartValueNetwork

    rng = np.random.default_rng(0)
    states = rng.uniform(-1, 1, size=(300, 3))
    space = FiniteStartSet(states=states, initial=[7], low=-np.ones(3), high=np.ones(3))
    curriculum = StartCurriculum(
        space,
        StartValueNetwork(space, hidden=(8,), fit_iters=3),
        SpatialGradient(delta=0.1),
        update_every=1,
        proposals=40,
        rng=np.random.default_rng(1),
    )
    first = curriculum.sample(6, rng)
    np.testing.assert_array_equal(first, np.repeat(states[7:8], 6, axis=0))
    recorder = EpisodeRecorder(space, num_envs=1)
    for k, start in enumerate(first):
        recorder.step(0, start)
        recorder.step(0, start * 0.5)
        recorder.end(0, success=k % 2 == 0)
    assert curriculum.observe(recorder.batch())
    assert curriculum.candidates.shape == (40, 3)
    rows = {tuple(r) for r in states}
    assert all(tuple(r) in rows for r in curriculum.candidates)
    np.testing.assert_allclose(curriculum.probabilities.sum(), 1.0)
    assert set(curriculum.stats()) == {"start_support", "start_entropy", "pm_mean", "pm_coverage"}


# -- episodes in, starts out --------------------------------------------------------------------
def test_the_recorder_builds_the_batch_a_hand_would():
    space = GridStartSpace(free=np.ones((4, 4), bool), goal=(3, 3))
    recorder = EpisodeRecorder(space, num_envs=2)
    recorder.step_all(np.array([[0, 0], [1, 1]]))
    recorder.step(0, [0, 1])
    recorder.end(1, success=True)  # sub-env 1 ends first: its episode is episode 0
    recorder.step(0, [0, 2])
    recorder.end(0, success=False)
    batch = recorder.batch()
    np.testing.assert_array_equal(batch.states, [[1, 1], [0, 0], [0, 1], [0, 2]])
    np.testing.assert_array_equal(batch.episode, [0, 1, 1, 1])
    np.testing.assert_array_equal(batch.success, [True, False])
    np.testing.assert_array_equal(batch.lengths, [1, 3])
    np.testing.assert_array_equal(batch.starts, [[1, 1], [0, 0]])
    assert recorder.batch().num_episodes == 0  # handed over once


@pytest.mark.parametrize(
    ("mistake", "message"),
    [
        (lambda r: r.end(0, True), "no recorded step"),
        (lambda r: r.step(0, [1.0]), "needs 2 finite coordinates"),
        (lambda r: r.step(0, [9.0, 0.0]), "outside the start space"),
        (lambda r: r.step(3, [0.0, 0.0]), "sub-env index 3"),
        (lambda r: r.step_all(np.zeros((3, 2))), r"step_all needs \(2, 2\)"),
    ],
)
def test_recorder_mistakes_are_one_clear_error(mistake, message):
    recorder = EpisodeRecorder(GridStartSpace(free=np.ones((4, 4), bool), goal=(3, 3)), 2)
    with pytest.raises(UserError, match=message):
        mistake(recorder)


def _batch(**change) -> TrajectoryBatch:
    fields = dict(
        states=np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 2.0]]),
        episode=np.array([0, 0, 1]),
        success=np.array([False, True]),
        lengths=np.array([2, 1]),
        starts=np.array([[0.0, 0.0], [2.0, 2.0]]),
    )
    return TrajectoryBatch(**{**fields, **change})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"lengths": np.array([2, 2])}, "add up to 4 steps"),
        ({"episode": np.array([0, 1, 1])}, "episode must number"),
        ({"success": np.array([0, 1])}, "success must be a bool"),
        ({"states": np.array([[0, 0], [1, 0], [2, 2]])}, "float"),
        ({"starts": np.array([[0.0, 0.0], [1.0, 1.0]])}, "first state"),
        ({"lengths": np.array([3, 0]), "episode": np.array([0, 0, 0])}, "at least one step"),
        (
            {
                "states": np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 2.0]]),
                "starts": np.array([[0.0, 0.0], [9.0, 2.0]]),
            },
            "outside",
        ),
    ],
)
def test_check_batch_names_each_inconsistency(change, message):
    space = GridStartSpace(free=np.ones((4, 4), bool), goal=(3, 3))
    assert check_batch(_batch(), space).num_episodes == 2
    with pytest.raises(UserError, match=message):
        check_batch(_batch(**change), space)


def test_start_queues_draw_the_same_starts_however_they_are_split():
    def sampler(seed: int):
        rng = np.random.default_rng(seed)
        return lambda n: rng.uniform(size=(n, 2))

    whole = StartQueue(sampler(3), chunk=4).take(11)
    queue = StartQueue(sampler(3), chunk=4)
    parts = np.concatenate([queue.take(1), queue.take(5), queue.take(0), queue.take(5)])
    np.testing.assert_array_equal(whole, parts)
    queues = StartQueues(sampler(3), num_envs=2, chunk=2)
    a0, a1, b0 = queues.next(0), queues.next(0), queues.next(1)
    np.testing.assert_array_equal(np.stack([a0, a1, b0]), whole[:3])  # draw order: 0, 0, 1
    queues.clear()
    assert all(len(q) == 0 for q in queues.queues)


# -- the task protocol --------------------------------------------------------------------------
def test_the_chain_is_a_task_and_keeps_its_three_outcomes_apart():
    pytest.importorskip("torch")
    from startcurriculum.rl import CategoricalPolicy, run_episodes

    class Always(CategoricalPolicy):
        """Every action ``side``."""

        def __init__(self, side: int):
            super().__init__(2, 2, (4,))
            self.side = side

        def act(self, obs, rng, deduplicate=False):
            return np.full(obs.shape[0], self.side, dtype=np.int64)

    task = check_task(make_task("chain", {"length": 6, "horizon": 2}))
    assert isinstance(task, VectorTask)
    # right: the goal (5) in 1 step from 4, not within 2 from 1 or 2; left: the pit (0) in 1
    # step from 1, in 2 from 2, not within 2 from 4
    starts = np.array([[4.0], [1.0], [2.0]])
    right = run_episodes(task, Always(1), starts, np.random.default_rng(0))
    left = run_episodes(task, Always(0), starts, np.random.default_rng(0))
    np.testing.assert_array_equal(right.success, [True, False, False])
    np.testing.assert_array_equal(right.terminated, [True, False, False])
    np.testing.assert_array_equal(right.truncated, [False, True, True])
    np.testing.assert_array_equal(left.success, [False, False, False])
    np.testing.assert_array_equal(left.terminated, [False, True, True])  # into the pit
    np.testing.assert_array_equal(left.lengths, [2, 1, 2])
    # the chain bootstraps on truncation; the mazes count the horizon as terminal
    np.testing.assert_array_equal(right.bootstrap, [False, True, True])
    maze = make_task("maze-discrete", {})
    assert maze.horizon_is_terminal and not chain_task.Chain.horizon_is_terminal


def test_gae_bootstraps_a_truncated_episode_by_hand():
    pytest.importorskip("torch")
    from startcurriculum.rl import gae

    # one 2-step episode, r = (0, 1), V = (0.5, 0.25), γ = 0.9, λ = 1, V(s_T) = 2
    rewards, values = np.array([0.0, 1.0]), np.array([0.5, 0.25])
    episode, lengths = np.array([0, 0]), np.array([2])
    adv, ret = gae(rewards, values, episode, lengths, 0.9, 1.0, bootstrap=np.array([2.0]))
    # R_1 = 1 + 0.9·2 = 2.8, R_0 = 0 + 0.9·2.8 = 2.52; A_t = R_t − V_t with λ = 1
    np.testing.assert_allclose(ret, [2.52, 2.8])
    np.testing.assert_allclose(adv, [2.02, 2.55])
    adv0, ret0 = gae(rewards, values, episode, lengths, 0.9, 1.0)
    np.testing.assert_allclose(ret0, [0.9, 1.0])
    np.testing.assert_allclose(adv0, [0.4, 0.75])


def test_trpo_feeds_the_critic_at_the_final_state_of_truncated_episodes():
    pytest.importorskip("torch")
    from startcurriculum.rl import TRPO, ValueFunction, collect, make_policy

    task = make_task("chain", {"length": 8, "horizon": 4})
    policy, value_fn = make_policy(task, hidden=(8,)), ValueFunction(2, hidden=(8,))
    rng = np.random.default_rng(0)
    rollout = collect(task, policy, lambda n: task.start_space.sample_uniform(n, rng), 60, rng)
    assert rollout.bootstrap.any()
    boot = TRPO(policy, value_fn, TRPOConfig(batch_size=60))._bootstrap_values(rollout)
    assert np.all(boot[~rollout.bootstrap] == 0.0) and np.all(boot[rollout.bootstrap] != 0.0)


def test_any_task_has_a_gymnasium_face():
    from gymnasium.utils.env_checker import check_env

    env = TaskEnv(make_task("chain", {"length": 5, "horizon": 4}))
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0, options={"start": [3.0]})
    assert info == {"success": False, "is_success": False}
    _, reward, terminated, truncated, info = env.step(1)
    assert reward == 1.0 and terminated and not truncated and info["is_success"]
    with pytest.raises(UserError, match="inside a wall"):
        env.reset(options={"start": [0.0]})
    wrapped = gym.make("startcurriculum/DiscreteMaze-v0")
    assert start_space_of(wrapped).shape == (30, 20)
    env.close()  # a task without close (the chain) is left as it is
    # a task with one (a MuJoCo task's rollout threads) is closed with its env
    task = make_task("chain", {"length": 5, "horizon": 4})
    closed = []
    task.close = lambda: closed.append(True)
    TaskEnv(task).close()
    assert closed == [True]


# -- a task in one file, trained through the API and the CLI ------------------------------------
def _success(run: Path) -> list[float]:
    with (run / "metrics.csv").open() as handle:
        return [float(row["success_rate"]) for row in csv.DictReader(handle)]


def test_the_chain_trains_through_the_public_api(tmp_path):
    pytest.importorskip("torch")
    config = TrainConfig(
        task="chain",
        imports=["chain_task"],
        task_options={"length": 12, "horizon": 20},
        curriculum="sg",
        iterations=40,
        seed=1,
        trpo=TRPOConfig(batch_size=300),
    )
    result = train(config, tmp_path / "run")
    success = _success(tmp_path / "run")
    assert len(success) == 8
    assert success[-1] > success[0] + 0.2, success
    assert result.success_rate == success[-1]
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert saved["task_options"] == {
        "length": 12,
        "horizon": 20,
        "finite": False,
        "evaluation_size": 0,
    }
    assert saved["trpo"]["fisher"] == "analytic" and saved["imports"] == ["chain_task"]


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return chain_task.run_cli(*args, cwd=cwd)


@pytest.mark.slow
def test_the_chain_trains_from_the_cli_and_reruns_from_its_config(tmp_path):
    pytest.importorskip("torch")
    common = ["--iterations", "30", "--batch-size", "300", "--seed", "2", "--no-progress"]
    first = _cli(
        "--import", "chain_task", "train", "--task", "chain", "--length", "12", *common,
        "--out", str(tmp_path / "a"), cwd=tmp_path,
    )  # fmt: skip
    assert first.returncode == 0, first.stderr
    success = _success(tmp_path / "a")
    assert success[-1] > success[0], success
    # config.json is enough to rerun: --from gives the same numbers
    again = _cli(
        "train", "--from", str(tmp_path / "a" / "config.json"), "--out", str(tmp_path / "b"),
        "--no-progress", cwd=tmp_path,
    )  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert _success(tmp_path / "b") == success
    wrong = _cli(
        "--import", "chain_task", "train", "--task", "chain", "--asymmetric", "--out", "x",
        cwd=tmp_path,
    )  # fmt: skip
    assert wrong.returncode == 2 and "--asymmetric is an option of maze-continuous" in wrong.stderr
    missing = _cli("--import", "no_such_module", "train", "--out", "x", cwd=tmp_path)
    assert missing.returncode == 2 and "cannot import task module" in missing.stderr


def test_a_finished_run_is_extended_by_a_larger_iteration_count(tmp_path):
    pytest.importorskip("torch")
    layout = tmp_path / "maze.txt"
    layout.write_text("....\n.#..\n...G\n")

    def config(iterations: int) -> TrainConfig:
        return TrainConfig(
            task_options={"layout": str(layout)},
            iterations=iterations,
            trpo=TRPOConfig(batch_size=200),
        )

    train(config(10), tmp_path / "short")
    train(config(15), tmp_path / "short", resume=True)
    train(config(15), tmp_path / "whole")

    def rows(run: str) -> list[dict[str, str]]:
        with (tmp_path / run / "metrics.csv").open() as handle:
            return [
                {k: v for k, v in row.items() if "time" not in k} for row in csv.DictReader(handle)
            ]

    assert [r["iteration"] for r in rows("short")] == ["5", "10", "15"]
    assert rows("short") == rows("whole")
    assert json.loads((tmp_path / "short" / "config.json").read_text())["iterations"] == 15
    with pytest.raises(UserError, match="differs in iterations"):
        train(config(12), tmp_path / "short", resume=True)
    # a selector whose schedule is tied to the planned length ("planned-length") is not
    # extended: SPCRL's temperature would jump
    spcrl = dataclasses.replace(config(10), curriculum="spcrl")
    train(spcrl, tmp_path / "spcrl")
    with pytest.raises(UserError, match="spcrl's schedule is tied to the planned 10 iterations"):
        train(dataclasses.replace(spcrl, iterations=15), tmp_path / "spcrl", resume=True)


def test_a_layouts_start_is_where_a_gymnasium_reset_without_a_start_begins(tmp_path):
    from startcurriculum.envs.grid.gym_envs import ContinuousMazeEnv, DiscreteMazeEnv

    layout = tmp_path / "maze.txt"
    layout.write_text("S..\n.#.\n..G\n")  # S at (0, 2): the first line is the top row
    for env in (DiscreteMazeEnv(layout=str(layout)), ContinuousMazeEnv(layout=str(layout))):
        for seed in range(3):
            env.reset(seed=seed)
            np.testing.assert_array_equal(env.unwrapped.task.controllable[0], [0.0, 2.0])
    plain = tmp_path / "plain.txt"
    plain.write_text("...\n.#.\n..G\n")
    env = DiscreteMazeEnv(layout=str(plain))
    seen = {tuple(env.reset(seed=seed)[0][:2]) for seed in range(30)}
    assert len(seen) > 3  # no S: uniform over the free cells


@pytest.mark.parametrize(("curriculum", "performance"), [("sg", "pmn"), ("rc", "pmm")])
def test_a_space_without_cells_trains_with_a_network_model_or_a_baseline(
    tmp_path, curriculum, performance
):
    pytest.importorskip("torch")
    config = TrainConfig(
        task="chain",
        imports=["chain_task"],
        task_options={"length": 8, "horizon": 12, "finite": True},
        curriculum=curriculum,
        performance=performance,
        iterations=10,
        proposals=20,
        map_every=5,
        trpo=TRPOConfig(batch_size=200),
    )
    train(config, tmp_path / "run")
    assert len(_success(tmp_path / "run")) == 2
    snapshot = np.load(tmp_path / "run" / "maps" / "iter_000010.npz")
    assert snapshot["candidates"].shape[1] == 1
    np.testing.assert_allclose(snapshot["probabilities"].sum(), 1.0)
    with pytest.raises(UserError, match="use a network PM model"):
        fresh = {"selector_options": {}, "performance_options": {}, "baseline_options": {}}
        fresh |= {"curriculum": "sg", "performance": "pmm"}
        train(TrainConfig(**{**config.__dict__, **fresh}), tmp_path / "map")
    assert not (tmp_path / "map").exists()  # refused before anything was written


def test_maps_of_a_run_without_cells_say_why_there_is_no_map(tmp_path):
    from startcurriculum.experiments.rundir import RunDirectory
    from startcurriculum.report.maps import load_snapshot

    run = RunDirectory(tmp_path)
    path = run.save_map(
        10, candidates=np.zeros((3, 7)), performance=np.zeros(3), probabilities=np.ones(3) / 3
    )
    with pytest.raises(UserError, match="holds proposal states, not a map"):
        load_snapshot(path)


@pytest.mark.parametrize(
    ("name", "options"),
    [("maze-discrete", {}), ("maze-continuous", {}), ("chain", {"length": 7}), ("maze-point", {})],
)
def test_start_coordinates_of_observations_match_the_state(name, options):
    if name == "maze-point":
        pytest.importorskip("mujoco")
    task = make_task(name, options)
    rng = np.random.default_rng(0)
    starts = task.start_space.sample_uniform(50, rng)
    obs = task.reset(starts)
    np.testing.assert_allclose(task.start_coordinates(obs), task.controllable, atol=1e-5)
    if isinstance(task.action_space, gym.spaces.Discrete):
        step = rng.integers(task.action_space.n, size=50)
    else:
        step = rng.standard_normal((50, *task.action_space.shape))
    obs = task.step(step).obs
    np.testing.assert_allclose(task.start_coordinates(obs), task.controllable, atol=1e-5)


def test_train_writes_its_rows_to_tensorboard(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    layout = tmp_path / "maze.txt"
    layout.write_text("....\n...G\n")
    config = TrainConfig(
        task_options={"layout": str(layout)}, iterations=10, trpo=TRPOConfig(batch_size=100)
    )
    train(config, tmp_path / "run", tensorboard=tmp_path / "tb")
    events = EventAccumulator(str(tmp_path / "tb"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"train/success_rate", "train/start_entropy", "train/pm_coverage"} <= tags
    assert [e.step for e in events.Scalars("train/success_rate")] == [5, 10]
    assert events.Scalars("train/success_rate")[-1].value == pytest.approx(
        _success(tmp_path / "run")[-1], abs=1e-6
    )
