"""Adapters for Gymnasium-Robotics mazes and Gymnasium MuJoCo envs: exact starts, the maze's
cells as the start space, its own success signal; and the SB3 PointMaze example."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from startcurriculum import GridStartSpace, StartDistribution, UserError
from startcurriculum.integrations import CurriculumWrapper

robotics = pytest.importorskip("gymnasium_robotics")
gym.register_envs(robotics)

from startcurriculum.integrations.robotics import maze_adapter, qpos_adapter  # noqa: E402

U_MAZE = [[1, 1, 1, 1, 1], [1, 0, 0, "g", 1], [1, 1, 1, 0, 1], [1, 0, 0, 0, 1], [1, 1, 1, 1, 1]]
ROOT = Path(__file__).resolve().parents[1]


def _point(**kwargs) -> gym.Env:
    return gym.make("PointMaze_UMaze-v3", maze_map=U_MAZE, continuing_task=False, **kwargs)


def test_the_point_maze_adapter_reads_the_maze():
    adapter = maze_adapter(_point())
    space = adapter.start_space
    # scale 1, 5 × 5 cells centred on the origin; x = column, y = row from the bottom
    assert space.shape == (5, 5)
    np.testing.assert_allclose(space.low, [-2.5, -2.5])
    np.testing.assert_allclose(space.goal_state, [1.0, 1.0])  # row 1, column 3
    assert space.goal == (3, 3)
    free = space.free.T[::-1].astype(int)  # drawn like the map, top row first: 1 = free
    expected = [[0, 0, 0, 0, 0], [0, 1, 1, 1, 0], [0, 0, 0, 1, 0], [0, 1, 1, 1, 0], [0, 0, 0, 0, 0]]
    np.testing.assert_array_equal(free, expected)
    # feasible: inside a free cell, within ±0.25 of its centre
    ok = space.is_feasible(np.array([[1.2, 1.2], [1.3, 1.0], [0.0, 0.0], [-1.0, -1.0]]))
    np.testing.assert_array_equal(ok, [True, False, False, True])


def test_starts_are_exact_and_success_is_the_envs_own():
    env = _point()
    wrapped = CurriculumWrapper(env, **maze_adapter(env).kwargs)
    obs, _ = wrapped.reset(seed=0, options={"start": [-1.1, -0.9]})
    np.testing.assert_allclose(obs["achieved_goal"], [-1.1, -0.9])
    np.testing.assert_allclose(obs["observation"][2:], [0.0, 0.0])
    np.testing.assert_allclose(obs["desired_goal"], [1.0, 1.0])  # no goal noise
    obs, _ = wrapped.reset(options={"start": [1.2, 1.1]})  # within 0.45 of the goal
    _, reward, terminated, _, info = wrapped.step(np.zeros(2, np.float32))
    assert terminated and reward == 1.0 and info["success"]
    assert info["curriculum_episode"].success
    space = wrapped.start_space
    p = np.zeros(space.n_cells)
    p[space.cell_index(np.array([[-1.0, -1.0]]))[0]] = 1.0
    wrapped.set_start_distribution(StartDistribution("cells", p))
    for _ in range(5):
        obs, _ = wrapped.reset()
        assert np.all(np.abs(obs["achieved_goal"] - [-1.0, -1.0]) <= 0.25 + 1e-9)
    with pytest.raises(UserError, match="infeasible"):
        wrapped.reset(options={"start": [0.0, 0.0]})


def test_a_maze_without_one_fixed_goal_is_refused():
    with pytest.raises(UserError, match="needs a fixed goal"):
        maze_adapter(gym.make("PointMaze_UMaze-v3"))


def test_the_ant_maze_adapter_moves_only_the_torso_xy():
    env = gym.make("AntMaze_UMaze-v5", maze_map=U_MAZE, continuing_task=False)
    adapter = maze_adapter(env)
    np.testing.assert_allclose(adapter.start_space.goal_state, [4.0, 4.0])  # scale 4
    wrapped = CurriculumWrapper(env, **adapter.kwargs)
    obs, _ = wrapped.reset(seed=0, options={"start": [-4.5, -3.5]})
    np.testing.assert_allclose(obs["achieved_goal"], [-4.5, -3.5])
    assert env.unwrapped.ant_env.data.qpos[2] > 0.3  # the torso stays at its reset height


def test_a_gymnasium_mujoco_env_by_qpos_indices():
    env = gym.make("InvertedPendulum-v5")
    space = GridStartSpace.from_bounds([-0.5, -0.2], [0.5, 0.2], cells=[10, 4])
    adapter = qpos_adapter(env, [0, 1], space)
    wrapped = CurriculumWrapper(
        env, **{**adapter.kwargs, "success_key": lambda reward, terminated, info: not terminated}
    )
    obs, _ = wrapped.reset(seed=0, options={"start": [0.3, 0.05]})
    np.testing.assert_allclose(obs[:2], [0.3, 0.05])
    np.testing.assert_allclose(env.unwrapped.data.qvel, [0.0, 0.0])
    with pytest.raises(UserError, match="indices must be 2 positions"):
        qpos_adapter(env, [0, 7], space)


@pytest.mark.slow
def test_the_sb3_point_maze_example_runs():
    pytest.importorskip("stable_baselines3")
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "sb3_point_maze.py"), "--steps", "1024",
         "--envs", "2", "--eval-every", "0"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "curriculum updates" in result.stdout
