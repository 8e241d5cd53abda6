"""The MuJoCo point mass in the G-maze (docs/paper-settings.md §3) against hand-checked cases.

Geometry: block (row i, col j) is the square [2j - 1, 2j + 1] × [2i - 1, 2i + 1]; a start keeps
at least 1.5 per axis from every block centre. The free corridor through the goal (10, 10) is
y ∈ [9.5, 10.5] for x ∈ [1.5, 10.5].
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import gymnasium as gym  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import startcurriculum  # noqa: E402, F401  (registers the Gymnasium ids)
from startcurriculum.envs import TaskEnv, make_task  # noqa: E402
from startcurriculum.envs.mujoco.point_maze import G_MAZE, PointMaze, PointMazeSettings  # noqa: E402
from startcurriculum.envs.registry import component_defaults  # noqa: E402
from startcurriculum.errors import UserError  # noqa: E402

# flag order: NW, N, NE, W, E, SW, S, SE
NW, N, NE, W, E, SW, S, SE = range(8)


@pytest.fixture(scope="module")
def maze() -> PointMaze:
    return PointMaze()


def test_layout_blocks_and_goal(maze):
    assert G_MAZE.shape == (7, 7) and G_MAZE.goal == (5, 5) and G_MAZE.start == (3, 3)
    np.testing.assert_array_equal(maze.start_space.goal_state, [10.0, 10.0])
    np.testing.assert_array_equal(maze.default_start, [6.0, 6.0])
    # row y = 6 reads "#.#S..#": blocks at x = 0, 4, 12
    assert [bool(G_MAZE.free[j, 3]) for j in range(7)] == [0, 1, 0, 1, 1, 1, 0]
    # the model: merged row boxes of the 30 blocks plus the ball
    assert maze.model.nq == 2 and maze.model.nu == 2
    np.testing.assert_allclose(maze.model.opt.timestep, 0.02)
    np.testing.assert_allclose(maze.model.actuator_ctrlrange, [[-5, 5], [-5, 5]])


@pytest.mark.parametrize(
    ("point", "feasible"),
    [
        ((6.0, 6.0), True),  # S
        ((10.0, 10.0), True),  # the goal
        ((1.5, 1.5), True),  # exactly 1.5 from blocks (0, 2), (2, 0), (0, 0): allowed
        ((1.49, 2.0), False),  # 1.49 from block (0, 2)
        ((10.5, 10.0), True),
        ((10.51, 10.0), False),  # block (12, 10)
        ((9.0, 8.0), False),  # on the face between blocks (8, 8) and (10, 8)
        ((4.0, 6.0), False),  # the centre of block (4, 6)
        ((3.0, 6.0), False),  # between corridor x = 2 and block (4, 6): 1.0 from its centre
        ((-0.5, 5.0), False),  # inside the outer wall
    ],
)
def test_feasibility_rule(maze, point, feasible):
    assert bool(maze.start_space.is_feasible(np.array([point]))[0]) is feasible


def test_map_and_initial_cells(maze):
    space = maze.start_space
    assert space.shape == (56, 56)
    np.testing.assert_array_equal(space.low, [-1, -1])
    np.testing.assert_array_equal(space.high, [13, 13])
    coords = np.stack(np.unravel_index(space.initial_index, space.shape), axis=1)
    assert sorted(map(tuple, coords.tolist())) == [(43, 43), (43, 44), (44, 43), (44, 44)]
    np.testing.assert_allclose(np.unique(space.cell_center(space.initial_index)), [9.875, 10.125])
    starts = space.sample_initial(200, np.random.default_rng(0))
    assert np.all(np.abs(starts - 10.0) <= 0.25)
    assert space.is_feasible(space.sample_uniform(500, np.random.default_rng(1))).all()
    # a free cell's centre is feasible: cell (10, 10) has centre (1.625, 1.625)
    assert space.free[10, 10] and not space.free[9, 10]  # centre 1.375 < 1.5


def test_ball_pushed_into_a_wall_stops_there(maze):
    maze.reset(np.array([[2.0, 6.0], [6.0, 6.0]]))
    for _ in range(60):
        maze.step(np.array([[-5.0, 0.0], [5.0, 0.0]]))
    x = maze.controllable[:, 0]
    # west wall x = 1 plus radius 0.5; east: block (12, 6) spans x ≥ 11, so x ≤ 10.5
    np.testing.assert_allclose(x, [1.5, 10.5], atol=5e-3)
    np.testing.assert_allclose(maze.velocity, 0.0, atol=1e-2)


def test_free_flight_is_newtonian(maze):
    """a = F / m = 5 / 10; after 3 time units (30 steps) x = 6 + ½·0.5·3² ≈ 8.25."""
    maze.reset(np.array([[6.0, 6.0]]))
    for _ in range(30):
        result = maze.step(np.array([[5.0, 0.0]]))
    np.testing.assert_allclose(maze.velocity, [[1.5, 0.0]], atol=1e-9)
    # semi-implicit Euler over 150 substeps of 0.02: x = 6 + a·dt²·k(k+1)/2
    np.testing.assert_allclose(maze.controllable, [[6 + 0.5 * 0.02**2 * 150 * 151 / 2, 6.0]])
    assert not result.terminated.any()


def test_success_within_half_a_unit_terminates_with_reward_one(maze):
    # (10, 9.6): 0.4 from the goal after a step of a tiny push; (9.4, 10): 0.6, no success
    obs = maze.reset(np.array([[10.0, 9.6], [9.4, 10.0]]))
    assert obs.shape == (2, 12)
    result = maze.step(np.zeros((2, 2)))
    np.testing.assert_array_equal(result.terminated, [True, False])
    np.testing.assert_array_equal(result.success, [True, False])
    np.testing.assert_array_equal(result.reward, [1.0, 0.0])
    assert result.reward.dtype == np.float32


def test_the_factor_options_cell_size_goal_tolerance_and_the_horizon():
    """The point-maze factor study's options: a coarser map whose 0.5-cells are unions of
    four 0.25-cells (132 free cells for 528), a wider success radius, a bootstrapped horizon."""
    coarse = PointMaze(cell_size=0.5)
    space = coarse.start_space
    assert space.shape == (28, 28) and len(space.free_cells) == 132
    coords = np.stack(np.unravel_index(space.initial_index, space.shape), axis=1)
    assert sorted(map(tuple, coords.tolist())) == [(21, 21), (21, 22), (22, 21), (22, 22)]
    assert np.all(np.abs(space.sample_initial(200, np.random.default_rng(0)) - 10.0) <= 0.5)
    fine = PointMaze().start_space
    # every 0.5-cell is free exactly where its four 0.25-cells are
    blocks = fine.free.reshape(28, 2, 28, 2).transpose(0, 2, 1, 3).reshape(28, 28, 4)
    np.testing.assert_array_equal(space.free, blocks.all(axis=2))
    np.testing.assert_array_equal(space.free, blocks.any(axis=2))
    wide = PointMaze(goal_tolerance=1.0)
    wide.reset(np.array([[9.2, 10.0], [8.9, 10.0]]))  # 0.8 and 1.1 from the goal
    np.testing.assert_array_equal(wide.step(np.zeros((2, 2))).success, [True, False])
    assert PointMaze().horizon_is_terminal
    assert not PointMaze(horizon_is_terminal=False).horizon_is_terminal
    options = {"cell_size": 0.5, "goal_tolerance": 1.0, "horizon_terminal": False}
    task = make_task("maze-point", options)
    assert task.start_space.shape == (28, 28) and not task.horizon_is_terminal
    with pytest.raises(UserError, match="does not divide"):
        PointMaze(cell_size=0.3)
    with pytest.raises(UserError, match="goal_tolerance"):
        PointMazeSettings(goal_tolerance=0.0)


def test_observation_layout_and_wall_flags(maze):
    obs = maze.reset(np.array([[10.0, 9.6], [6.0, 6.0], [1.52, 1.52], [2.0, 10.48]]))
    assert obs.dtype == np.float32 and obs.shape == (4, 12)
    np.testing.assert_allclose(obs[:, :2], [[10, 9.6], [6, 6], [1.52, 1.52], [2, 10.48]], rtol=1e-6)
    np.testing.assert_array_equal(obs[:, 2:4], 0.0)
    flags = obs[:, 4:]
    # (10, 9.6): block (10, 8) below is 0.6 away; the diagonals reach 0.53 per axis: to y 9.07
    # (clear of y ≤ 9) and x 10.53 (clear of x ≥ 11)
    np.testing.assert_array_equal(np.flatnonzero(flags[0]), [S])
    # (6, 6): every block 1 away along the axes, diagonal blocks farther
    np.testing.assert_array_equal(flags[1], 0.0)
    # (1.52, 1.52): west and south walls 0.52 away; the diagonal rays reach 0.53 per axis, so
    # NW and SE cross x = 1 or y = 1 into the walls, and SW runs through the corner (1, 1)
    np.testing.assert_array_equal(np.flatnonzero(flags[2]), [NW, W, SW, S, SE])
    # (2, 10.48): the top wall y ≥ 11 is 0.52 away (N, and NW/NE reach y 11.01); W is 1 away
    np.testing.assert_array_equal(np.flatnonzero(flags[3]), [NW, N, NE])
    # observe() is the observation at velocity 0
    np.testing.assert_array_equal(maze.observe(np.array([[10.0, 9.6]])), obs[:1])


def test_wall_flags_near_a_convex_corner(maze):
    # block (8, 4) spans [7, 9] × [3, 5]; the ball may roll round its corner (9, 5) closer than
    # a start may lie: at (9.4, 5.4) only the SW ray (to 8.87, 4.87) enters it
    flags = maze.wall_flags(np.array([[9.4, 5.4]]))[0]
    np.testing.assert_array_equal(np.flatnonzero(flags), [SW])


def test_batched_stepping_equals_stepping_each_episode_alone():
    rng = np.random.default_rng(3)
    batch = PointMaze()
    starts = batch.start_space.sample_uniform(6, rng)
    actions = rng.normal(0.0, 4.0, size=(40, 6, 2))
    batch.reset(starts)
    together = [batch.step(a).obs for a in actions]
    alone = PointMaze()
    for k in range(6):
        alone.reset(starts[k : k + 1])
        for t, a in enumerate(actions):
            np.testing.assert_array_equal(alone.step(a[k : k + 1]).obs[0], together[t][k])


def test_threads_give_the_same_trajectories():
    rng = np.random.default_rng(4)
    one, two = PointMaze(threads=1), PointMaze(threads=2)
    starts = one.start_space.sample_uniform(64, rng)
    one.reset(starts)
    two.reset(starts)
    for a in rng.normal(0.0, 4.0, size=(10, 64, 2)):
        np.testing.assert_array_equal(one.step(a).obs, two.step(a).obs)
    two.close()


def test_reset_some(maze):
    maze.reset(np.array([[6.0, 6.0], [2.0, 2.0], [10.0, 2.0]]))
    for _ in range(5):
        maze.step(np.full((3, 2), 3.0))
    before = maze.controllable
    obs = maze.reset_some(np.array([0, 2]), np.array([[8.0, 6.0], [2.0, 6.0]]))
    np.testing.assert_allclose(obs[:, :4], [[8, 6, 0, 0], [2, 6, 0, 0]])
    after = maze.controllable
    np.testing.assert_array_equal(after[[0, 2]], [[8.0, 6.0], [2.0, 6.0]])
    np.testing.assert_array_equal(after[1], before[1])
    np.testing.assert_array_equal(maze.velocity[[0, 2]], 0.0)
    assert maze.velocity[1, 0] > 0


def test_wall_start_is_refused(maze):
    with pytest.raises(UserError, match="inside a wall block"):
        maze.reset(np.array([[6.0, 6.0], [4.0, 6.0]]))
    with pytest.raises(UserError, match="inside a wall block"):
        maze.reset(np.array([[10.52, 10.0]]))  # the ball would overlap block (12, 10) by 0.02
    # states the dynamics reach restart: pressed into a wall (soft contact), round a corner
    reached = np.array([[10.5001, 10.0], [9.4, 5.4]])
    assert not maze.start_space.is_feasible(reached).any()
    np.testing.assert_array_equal(maze.reset(reached)[:, :2], reached.astype(np.float32))
    with pytest.raises(UserError, match="outside the box"):
        maze.reset(np.array([[14.0, 6.0]]))
    with pytest.raises(ValueError, match="NaN"):
        maze.reset(np.array([[6.0, 6.0]]))
        maze.step(np.array([[np.nan, 0.0]]))


def test_registered_task_and_baseline_constants():
    task = make_task("maze-point", {"horizon": 50})
    assert isinstance(task, PointMaze) and task.horizon == 50
    assert task.horizon_is_terminal and not task.walk_resets_state
    assert PointMazeSettings().horizon == 500

    assert component_defaults("maze-point", "rc") == {
        "n_new": 200,
        "n_old": 100,
        "walk_steps": 50,
        "walk_states": 10000,
    }
    assert component_defaults("maze-point", "sagg-riac") == {"new_starts": 300}
    assert component_defaults("maze-continuous", "rc") == {}


def test_gymnasium_face():
    env = gym.make("startcurriculum/PointGMaze-v0")
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs[:2], [6.0, 6.0])
    assert info["is_success"] is False
    obs, info = env.reset(options={"start": (10.0, 9.6)})
    obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and not truncated and reward == 1.0
    assert info["is_success"] and info["success"]
    with pytest.raises(UserError):
        env.reset(options={"start": (4.0, 6.0)})
    assert env.spec.max_episode_steps is None  # TaskEnv truncates at the task's horizon
    env.close()


def test_gymnasium_truncates_at_the_horizon():
    env = TaskEnv(PointMaze(horizon=3))
    env.reset(options={"start": (6.0, 6.0)})
    outcomes = [env.step(np.zeros(2))[2:4] for _ in range(3)]
    assert outcomes == [(False, False), (False, False), (False, True)]


def test_env_checker():
    env = gym.make("startcurriculum/PointGMaze-v0", horizon=20)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.slow
def test_train_smoke_through_the_cli(tmp_path):
    out = tmp_path / "point"
    result = subprocess.run(
        [
            sys.executable, "-m", "startcurriculum.cli", "train", "--task", "maze-point",
            "--horizon", "100", "--iterations", "2", "--batch-size", "2000", "--update-every",
            "1", "--out", str(out), "--no-progress",
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["task"] == "maze-point" and config["task_options"]["horizon"] == 100
    rows = (out / "metrics.csv").read_text().splitlines()
    assert len(rows) >= 3


def test_fig6a_preset_and_the_baselines_it_builds(tmp_path):
    from startcurriculum.experiments.components import make_baseline
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import plan

    preset = get_preset("fig6a")
    assert list(preset.methods) == [
        "ust", "sg-pmm", "tpg-pmm-0.2", "tpg-pmm-1.0", "spcrl-pmm", "rc", "asp", "asp-rc",
        "sagg-riac",
    ]  # fmt: skip
    assert (preset.paper_seeds, preset.paper_iterations) == (10, 1500)
    jobs = {job.method: job.config for job in plan(preset, 1, 3, tmp_path)}
    for config in jobs.values():
        assert config.task == "maze-point" and config.task_options["horizon"] == 500
        assert config.trpo.batch_size == 20000 and config.trpo.discount == 0.998
        assert (config.trpo.max_kl, config.trpo.damping) == (5e-4, 5e-3)
    assert jobs["tpg-pmm-0.2"].selector_options["temperature"] == 0.2
    assert jobs["tpg-pmm-1.0"].selector_options["temperature"] == 1.0
    # the task's RC constants reach config.json
    assert jobs["rc"].baseline_options["n_new"] == 200 and jobs["rc"].selector_options == {}
    space = PointMaze().start_space
    rng = np.random.default_rng(0)
    rc = make_baseline(jobs["rc"], space, rng)
    assert (rc.n_new, rc.n_old, rc.walk_steps, rc.walk_states) == (200, 100, 50, 10000)
    assert make_baseline(jobs["sagg-riac"], space, rng).new_starts == 300


def test_rc_walks_from_the_goal_go_on_through_it():
    # The initial starts lie within 0.5 of the goal, so a walk's first step is often a
    # success: it must go on (only a failure ends a walk), and the expansion spreads out.
    pytest.importorskip("mujoco")
    from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum
    from startcurriculum.envs import make_task

    task = make_task("maze-point", {})
    rc = ReverseCurriculum(
        task.start_space, task, walk_states=500, walk_steps=50, rng=np.random.default_rng(0)
    )
    states = rc.expand(task.start_space.sample_initial(10, np.random.default_rng(1)))
    assert states.shape == (500, 2) and np.isfinite(states).all()
    assert rc.extra_steps == 500  # ten walks of 50 steps, none cut short
    assert np.linalg.norm(states - [10.0, 10.0], axis=1).max() > 0.5


@pytest.mark.slow
@pytest.mark.parametrize("curriculum", ["rc", "asp-rc"])
def test_the_rc_baselines_train_on_the_point_maze(tmp_path, curriculum):
    pytest.importorskip("mujoco")
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.train import train
    from startcurriculum.rl.config import TRPOConfig

    config = TrainConfig(
        task="maze-point",
        curriculum=curriculum,
        iterations=5,
        eval_rollouts=1,
        trpo=TRPOConfig(batch_size=2000, discount=0.998),
    )
    result = train(config, tmp_path / "run")
    assert result.iterations == 5


def test_the_mujoco_mazes_bring_the_papers_learner_wherever_a_run_is_made():
    from startcurriculum.cli import build_parser
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.options import config_from_args

    # docs/paper-settings.md §4: batch, discount, step size and damping of each maze's TRPO
    expected = {"maze-point": (20000, 0.998, 5e-4, 5e-3), "maze-ant": (80000, 0.998, 1e-2, 1e-3)}
    for task, learner in expected.items():
        library = TrainConfig(task=task).trpo
        args = build_parser().parse_args(["train", "--task", task, "--out", "r"])
        cli = config_from_args(args).trpo
        for trpo in (library, cli):
            assert (trpo.batch_size, trpo.discount, trpo.max_kl, trpo.damping) == learner
    # the grid mazes keep the library's learner
    assert TrainConfig(task="maze-continuous").trpo.batch_size == 3200
