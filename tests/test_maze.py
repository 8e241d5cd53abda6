"""Discrete-maze dynamics, the paper's layout, layout files and the Gymnasium face."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import startcurriculum  # noqa: F401  (registers the Gymnasium ids)
from startcurriculum.envs import DiscreteMaze, parse_layout
from startcurriculum.envs.layout import load_layout, paper_layout
from startcurriculum.errors import UserError

# The paper's walls as rectangles (x0, y0, width, height), docs/paper-settings.md §1.
WALL_RECTS = [
    (3, 3, 1, 4), (4, 6, 3, 1), (7, 6, 1, 3), (7, 0, 1, 3), (8, 2, 3, 1), (10, 3, 1, 3),
    (14, 5, 1, 7), (13, 2, 3, 1), (14, 0, 1, 2), (19, 2, 1, 3), (20, 4, 5, 1), (23, 0, 1, 4),
    (27, 0, 1, 5), (24, 5, 1, 3), (21, 6, 1, 1), (18, 4, 1, 7), (15, 11, 4, 1), (8, 8, 6, 1),
    (4, 10, 2, 1), (5, 11, 9, 1), (3, 14, 1, 6), (23, 8, 4, 1), (26, 9, 1, 3), (22, 8, 1, 7),
    (27, 15, 3, 1), (26, 15, 1, 2), (7, 15, 16, 1), (16, 16, 1, 2), (10, 18, 1, 2),
]  # fmt: skip


def test_paper_layout_matches_wall_rectangles():
    layout = paper_layout()
    walls = np.zeros((30, 20), bool)
    for x0, y0, w, h in WALL_RECTS:
        walls[x0 : x0 + w, y0 : y0 + h] = True
    np.testing.assert_array_equal(layout.free, ~walls)
    assert layout.free.sum() == 475 and walls.sum() == 125
    assert layout.goal == (25, 1)


def test_farthest_cell_is_91_moves_from_goal():
    layout = paper_layout()
    dist = np.full(layout.shape, -1)
    dist[layout.goal] = 0
    frontier = [layout.goal]
    while frontier:
        nxt = []
        for x, y in frontier:
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                u, v = x + dx, y + dy
                if 0 <= u < 30 and 0 <= v < 20 and layout.free[u, v] and dist[u, v] < 0:
                    dist[u, v] = dist[x, y] + 1
                    nxt.append((u, v))
        frontier = nxt
    assert dist.max() == 91 and (dist[layout.free] >= 0).all()


def test_moves_walls_edges_and_goal():
    maze = DiscreteMaze()
    # (0,0): up → (0,1); (0,0) left → stays (edge); (6,1) right → (7,1) is a wall → stays;
    # (24,1) right → goal (25,1); (25,2) down → goal
    starts = np.array([[0, 0], [0, 0], [6, 1], [24, 1], [25, 2]])
    maze.reset(starts)
    obs, reward, terminated, _ = maze.step(np.array([0, 3, 1, 1, 2]))
    np.testing.assert_array_equal(maze.controllable, [[0, 1], [0, 0], [6, 1], [25, 1], [25, 1]])
    np.testing.assert_array_equal(terminated, [False, False, False, True, True])
    np.testing.assert_array_equal(reward, [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(obs[:, :2], maze.controllable)


def test_neighbour_bits_order():
    maze = DiscreteMaze()
    obs = maze.reset(np.array([[0, 0], [24, 1], [8, 1]]))
    # order: (x-1,y+1) (x,y+1) (x+1,y+1) (x-1,y) (x+1,y) (x-1,y-1) (x,y-1) (x+1,y-1)
    np.testing.assert_array_equal(obs[0, 2:], [1, 0, 0, 1, 0, 1, 1, 1])
    # (24,1): (23,2) wall, (24,2) free, (25,2) free, (23,1) wall, (25,1) goal (free),
    # (23,0) wall, (24,0) free, (25,0) free
    np.testing.assert_array_equal(obs[1, 2:], [1, 0, 0, 1, 0, 1, 0, 0])
    # (8,1): (7,2) wall, (8,2) wall, (9,2) wall, (7,1) wall, (9,1) free, (7,0) wall, ...
    np.testing.assert_array_equal(obs[2, 2:], [1, 1, 1, 1, 0, 1, 0, 0])


def test_reset_some_and_bad_starts():
    maze = DiscreteMaze()
    maze.reset(np.array([[0, 0], [1, 1]]))
    maze.reset_some(np.array([1]), np.array([[2, 2]]))
    np.testing.assert_array_equal(maze.controllable, [[0, 0], [2, 2]])
    with pytest.raises(UserError, match="inside a wall"):
        maze.reset(np.array([[7, 1]]))
    with pytest.raises(UserError, match="outside the grid"):
        maze.reset(np.array([[30, 0]]))


def test_parse_layout_conventions():
    layout = parse_layout("S.#\n..G\n")
    assert layout.shape == (3, 2)
    assert layout.goal == (2, 0) and layout.start == (0, 1)
    assert not layout.free[2, 1] and layout.free[0, 1]
    assert parse_layout(layout.to_ascii()).to_ascii() == layout.to_ascii()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("...\n..\n..G\n", "line 2: row has 2 characters, the first row has 3"),
        ("..x\n..G\n", "line 1: unknown character 'x' at column 3"),
        ("...\n...\n", "no goal 'G'"),
        ("G..\n..G\n", "line 2: a second goal 'G'"),
        ("S.S\n..G\n", "line 1: a second start 'S'"),
        (".#.\n##G\n", "line 1: free cell at column 1 cannot reach the goal"),
        ("", "the layout is empty"),
        ("\n..G\n", "line 1: empty line"),
    ],
)
def test_bad_layouts_name_the_line(text, message):
    with pytest.raises(UserError, match=message):
        parse_layout(text, name="bad.txt")


def test_layout_files(tmp_path):
    path = tmp_path / "maze.txt"
    path.write_text("....\n.#.G\n")
    layout = load_layout(path)
    assert layout.goal == (3, 0)
    with pytest.raises(UserError, match="does not exist"):
        load_layout(tmp_path / "missing.txt")
    maze = DiscreteMaze(layout=path, horizon=7)
    assert maze.start_space.shape == (4, 2) and maze.horizon == 7


def test_gymnasium_env_checker_and_start_option():
    env = gym.make("startcurriculum/DiscreteMaze-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0, options={"start": (24, 1)})
    np.testing.assert_array_equal(obs[:2], [24, 1])
    obs, reward, terminated, truncated, info = env.step(1)
    assert reward == 1.0 and terminated and not truncated and info["success"]
    with pytest.raises(UserError, match="inside a wall"):
        env.reset(options={"start": (7, 1)})


def test_gymnasium_truncates_at_horizon(tmp_path):
    path = tmp_path / "maze.txt"
    path.write_text("....G\n")
    env = gym.make("startcurriculum/DiscreteMaze-v0", layout=str(path), horizon=3)
    env.reset(options={"start": (0, 0)})
    outcomes = [env.step(3)[2:4] for _ in range(3)]
    assert outcomes == [(False, False), (False, False), (False, True)]


def test_bumping_at_the_goal_is_not_success():
    maze = DiscreteMaze(layout=parse_layout("...\n..G\n"))
    maze.reset(np.array([[2, 0], [2, 0]]))
    _, reward, terminated, _ = maze.step(np.array([1, 0]))  # right: edge, stays; up: leaves
    np.testing.assert_array_equal(terminated, [False, False])
    _, reward, terminated, _ = maze.step(np.array([1, 2]))  # the second walks back in
    np.testing.assert_array_equal(terminated, [False, True])
    np.testing.assert_array_equal(reward, [0, 1])


def test_success_rule_stay_counts_a_bump_on_the_goal():
    maze = DiscreteMaze(layout=parse_layout("...\n..G\n"), success_rule="stay")
    maze.reset(np.array([[2, 0], [2, 0], [1, 0]]))
    # right: the edge, it stays on the goal; up: it leaves; the third walks in
    _, reward, terminated, success = maze.step(np.array([1, 0, 1]))
    np.testing.assert_array_equal(terminated, [True, False, True])
    np.testing.assert_array_equal(success, terminated)
    np.testing.assert_array_equal(reward, [1, 0, 1])


def test_success_rule_is_checked_and_reaches_the_task_through_the_registry():
    from startcurriculum.envs.registry import make_task

    with pytest.raises(UserError, match="unknown success rule 'always'; valid are enter, stay"):
        DiscreteMaze(success_rule="always")
    task = make_task("maze-discrete", {"success_rule": "stay"})
    assert task.success_rule == "stay"
    assert make_task("maze-discrete", {}).success_rule == "enter"
