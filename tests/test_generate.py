"""Generated mazes (envs/generate.py) and the ``maze`` command: valid, deterministic layouts of
four kinds, their statistics, and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from startcurriculum.envs.generate import (
    GOAL_RULES,
    KINDS,
    generate_maze,
    maze_stats,
    parse_size,
)
from startcurriculum.envs.layout import load_layout, parse_layout
from startcurriculum.errors import UserError

SIZE = (15, 11)


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "startcurriculum.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def edges(free: np.ndarray) -> int:
    """Free-cell 4-adjacencies (each pair once)."""
    return int((free[1:, :] & free[:-1, :]).sum() + (free[:, 1:] & free[:, :-1]).sum())


def dead_ends(free: np.ndarray) -> int:
    padded = np.pad(free, 1).astype(int)
    count = padded[2:, 1:-1] + padded[:-2, 1:-1] + padded[1:-1, 2:] + padded[1:-1, :-2]
    return int((free & (count == 1)).sum())


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_kind_is_a_valid_layout(kind, seed, tmp_path):
    maze = generate_maze(kind, *SIZE, seed)
    assert maze.shape == SIZE and maze.free[maze.goal]
    path = tmp_path / "maze.txt"
    path.write_text(maze.to_ascii())
    loaded = load_layout(path)  # raises unless every free cell reaches the goal
    assert np.array_equal(loaded.free, maze.free) and loaded.goal == maze.goal
    assert loaded.free.sum() > SIZE[0] * SIZE[1] // 3


@pytest.mark.parametrize("kind", KINDS)
def test_goal_rules(kind):
    corner = generate_maze(kind, *SIZE, 0, goal="corner")
    assert corner.goal == (SIZE[0] - 1, 0)  # the corner cell is free in every kind here
    room = generate_maze(kind, *SIZE, 0, goal="room")
    assert np.array_equal(room.free, corner.free)  # the rule moves the goal only
    if kind == "perfect":  # a braided maze this small may have no dead end left
        end = generate_maze(kind, *SIZE, 0, goal="dead-end")
        x, y = end.goal
        nbrs = [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
        inside = [(a, b) for a, b in nbrs if 0 <= a < SIZE[0] and 0 <= b < SIZE[1]]
        assert sum(bool(end.free[c]) for c in inside) == 1


def test_room_goal_is_a_room_centre():
    maze = generate_maze("rooms", 29, 19, 0, goal="room")
    x, y = maze.goal
    assert maze.free[x - 1 : x + 2, y - 1 : y + 2].all()  # inside a room, not in a door
    perfect = generate_maze("perfect", 29, 19, 0, goal="room")
    assert perfect.goal == (14, 8)  # all cells tie: the free cell nearest the centre (14, 9)


def test_no_dead_end_is_one_clear_error():
    with pytest.raises(UserError, match="no dead end"):
        generate_maze("rooms", 29, 19, 0, goal="dead-end")


@pytest.mark.parametrize("kind", KINDS)
def test_deterministic_from_the_seed(kind):
    text = generate_maze(kind, *SIZE, 7).to_ascii()
    assert generate_maze(kind, *SIZE, 7).to_ascii() == text
    assert generate_maze(kind, *SIZE, 8).to_ascii() != text


@pytest.mark.parametrize("seed", range(5))
def test_perfect_is_a_tree_and_braided_has_loops(seed):
    perfect = generate_maze("perfect", 21, 15, seed).free
    assert edges(perfect) == perfect.sum() - 1  # connected (the layout checks) and E = V - 1
    assert perfect.sum() == 11 * 8 + (11 * 8 - 1)  # every lattice cell, and one wall per link
    braided = generate_maze("braided", 21, 15, seed).free
    assert edges(braided) > braided.sum() - 1
    assert dead_ends(braided) < dead_ends(perfect)
    assert (braided >= perfect).all()  # braiding only opens walls of the same seed's maze


def test_statistics_of_a_hand_drawn_layout():
    # ..#    y=1: (0,1) (1,1) free, (2,1) wall
    # ..G    y=0: (0,0) (1,0) free, goal (2,0)
    stats = maze_stats(parse_layout("..#\n..G\n"))
    assert stats["free_cells"] == 5 and stats["goal"] == [2, 0]
    # distances to (2,0): (1,0) 1, (0,0) 2, (1,1) 2, (0,1) 3
    assert stats["mean_distance"] == pytest.approx(8 / 4) and stats["max_distance"] == 3
    # one free neighbour: the goal only (its left); (1,0) has three, the rest two
    assert stats["dead_end_fraction"] == pytest.approx(1 / 5)
    # the 2 x 2 block: its four cells 2, the goal 1
    assert stats["mean_corridor_width"] == pytest.approx(9 / 5)
    assert maze_stats(generate_maze("perfect", *SIZE, 0))["mean_corridor_width"] == 1.0


def test_sizes_and_kinds_are_checked():
    assert parse_size("29x19") == (29, 19) and parse_size("8X6") == (8, 6)
    for text in ("29", "29x", "axb", "1x2x3"):
        with pytest.raises(UserError, match="WxH"):
            parse_size(text)
    for kind in ("perfect", "braided", "rooms"):
        with pytest.raises(UserError, match="odd sides"):
            generate_maze(kind, 28, 19, 0)
    assert generate_maze("open", 28, 18, 0).shape == (28, 18)
    with pytest.raises(UserError, match="at least 3"):
        generate_maze("open", 2, 9, 0)
    with pytest.raises(UserError, match="unknown maze kind"):
        generate_maze("spiral", 9, 9, 0)
    with pytest.raises(UserError, match="unknown goal rule"):
        generate_maze("perfect", 9, 9, 0, goal="middle")
    assert set(GOAL_RULES) == {"corner", "dead-end", "room"}


def assert_one_line_error(result: subprocess.CompletedProcess, fragment: str) -> None:
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def test_cli_generate_and_stats(tmp_path):
    out = tmp_path / "mazes" / "braided.txt"
    args = ("maze", "generate", "--kind", "braided", "--size", "15x11", "--seed", "4")
    result = cli(*args, "--out", str(out))
    assert result.returncode == 0, result.stderr
    (line,) = result.stdout.strip().splitlines()
    printed = json.loads(line)
    layout = load_layout(out)
    assert out.read_text() == generate_maze("braided", 15, 11, 4).to_ascii()
    assert printed["kind"] == "braided" and printed["goal_rule"] == "corner"
    assert {k: printed[k] for k in maze_stats(layout)} == maze_stats(layout)

    assert_one_line_error(cli(*args, "--out", str(out)), "--overwrite")
    again = cli(*args, "--goal", "room", "--out", str(out), "--overwrite")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["goal_rule"] == "room"

    stats = cli("maze", "stats", str(out))
    assert stats.returncode == 0, stats.stderr
    assert json.loads(stats.stdout) == {"file": str(out), **maze_stats(load_layout(out))}


def test_cli_refuses_bad_sizes_and_kinds(tmp_path):
    out = str(tmp_path / "m.txt")
    base = ("maze", "generate", "--out", out)
    assert_one_line_error(cli(*base, "--kind", "perfect", "--size", "28x19"), "odd sides")
    assert_one_line_error(cli(*base, "--kind", "open", "--size", "big"), "WxH")
    assert_one_line_error(cli(*base, "--kind", "spiral", "--size", "9x9"), "invalid choice")
    assert_one_line_error(cli("maze", "stats", str(tmp_path / "none.txt")), "does not exist")
    assert not Path(out).exists()


@pytest.mark.slow
def test_the_discrete_maze_trains_on_a_generated_layout(tmp_path):
    layout = tmp_path / "perfect.txt"
    made = cli("maze", "generate", "--kind", "perfect", "--size", "11x7", "--out", str(layout))
    assert made.returncode == 0, made.stderr
    run = tmp_path / "run"
    result = cli(
        "train", "--layout", str(layout), "--iterations", "5", "--batch-size", "200",
        "--out", str(run), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (run / "done.json").exists()
    assert json.loads((run / "config.json").read_text())["task_options"]["layout"] == str(layout)


def test_a_gen_spec_is_the_generated_maze_wherever_a_layout_is_read():
    spec = "gen:perfect:15x11:4:dead-end"
    layout = load_layout(spec)
    made = generate_maze("perfect", 15, 11, 4, goal="dead-end")
    assert np.array_equal(layout.free, made.free) and layout.goal == made.goal
    assert layout.name == spec
    default = load_layout("gen:open:9x7:2")  # the goal rule may be left out
    assert default.goal == generate_maze("open", 9, 7, 2).goal


@pytest.mark.parametrize(
    "spec, words",
    [
        ("gen:perfect:15x11", "gen:KIND:WxH:SEED"),
        ("gen:spiral:15x11:1", "unknown maze kind"),
        ("gen:perfect:15by11:1", "is not WxH"),
        ("gen:perfect:15x11:one", "not an integer"),
        ("gen:perfect:15x11:-1", "0 or more"),
        ("gen:perfect:14x11:1", "odd sides"),
        ("gen:perfect:15x11:1:middle", "unknown goal rule"),
    ],
)
def test_a_malformed_gen_spec_is_one_clear_error(spec, words):
    with pytest.raises(UserError, match=words):
        load_layout(spec)


def test_train_reads_a_gen_spec(tmp_path):
    run = tmp_path / "run"
    result = cli(
        "train", "--layout", "gen:rooms:11x9:1:room", "--iterations", "2", "--batch-size", "200",
        "--out", str(run), "--no-progress",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    config = json.loads((run / "config.json").read_text())
    assert config["task_options"]["layout"] == "gen:rooms:11x9:1:room"
