"""FrozenLake's features in the discrete maze: holes (layout 'H', generated 'frozen' lakes) end
an episode as a failure and are never starts; slip sends a move to either side with p / 2
each, from the task's own generator, which a resumed run restores."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from startcurriculum.envs import DiscreteMaze
from startcurriculum.envs.generate import generate_maze
from startcurriculum.envs.layout import parse_layout
from startcurriculum.errors import UserError

# y = 3 ....      holes at (1, 2), (3, 2), (3, 1), (0, 0); goal (3, 0)
# y = 2 .H.H
# y = 1 ...H
# y = 0 H..G
LAKE = "....\n.H.H\n...H\nH..G\n"


def test_holes_are_neither_free_nor_walls_and_round_trip() -> None:
    layout = parse_layout(LAKE)
    assert layout.has_holes and layout.holes is not None
    assert sorted(map(tuple, np.argwhere(layout.holes).tolist())) == [
        (0, 0),
        (1, 2),
        (3, 1),
        (3, 2),
    ]
    assert not (layout.free & layout.holes).any() and layout.free.sum() == 12
    assert layout.to_ascii() == LAKE
    assert not parse_layout("..G\n").has_holes and parse_layout("..G\n").holes is None


def test_a_cell_cut_off_by_holes_is_refused() -> None:
    with pytest.raises(UserError, match="cannot reach the goal .*without entering a hole"):
        parse_layout(".H.\nHH.\n..G\n")


def test_entering_a_hole_ends_the_episode_as_a_failure() -> None:
    maze = DiscreteMaze(parse_layout(LAKE))
    maze.reset(np.array([[1.0, 3.0], [2.0, 1.0], [2.0, 0.0]]))
    result = maze.step(np.array([2, 1, 1]))  # down into (1, 2), right into (3, 1), right to G
    np.testing.assert_array_equal(result.terminated, [True, True, True])
    np.testing.assert_array_equal(result.success, [False, False, True])
    np.testing.assert_array_equal(result.reward, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(maze.controllable, [[1, 2], [3, 1], [3, 0]])
    # the observation's wall bits do not show holes: (2, 2) between two holes sees no wall
    (obs,) = maze.reset(np.array([[2.0, 2.0]]))
    assert obs[2:].sum() == 0


def test_holes_are_not_starts() -> None:
    maze = DiscreteMaze(parse_layout(LAKE))
    assert maze.start_space.free.sum() == 12
    starts = maze.start_space.sample_uniform(2000, np.random.default_rng(0))
    assert not parse_layout(LAKE).holes[starts[:, 0].astype(int), starts[:, 1].astype(int)].any()
    with pytest.raises(UserError, match=r"start \(1.0, 2.0\) lies in a hole"):
        maze.reset(np.array([[1.0, 2.0]]))


def test_slip_goes_to_either_side_with_half_its_probability_each() -> None:
    n = 30_000
    maze = DiscreteMaze(parse_layout(LAKE), slip=2 / 3, seed=0)
    maze.reset(np.repeat([[1.0, 1.0]], n, axis=0))
    maze.step(np.zeros(n, dtype=int))  # up, from (1, 1)
    counts = Counter(map(tuple, maze.controllable.astype(int).tolist()))
    assert set(counts) == {(1, 2), (2, 1), (0, 1)}  # up (a hole), right, left; never down
    assert all(abs(c / n - 1 / 3) < 0.015 for c in counts.values())
    again = DiscreteMaze(parse_layout(LAKE), slip=2 / 3, seed=0)
    again.reset(np.repeat([[1.0, 1.0]], n, axis=0))
    again.step(np.zeros(n, dtype=int))
    np.testing.assert_array_equal(again.controllable, maze.controllable)


def test_without_slip_nothing_is_drawn() -> None:
    maze = DiscreteMaze(parse_layout(LAKE))
    before = maze.rng.bit_generator.state
    maze.reset(np.array([[0.0, 3.0]]))
    maze.step(np.array([1]))
    assert maze.rng.bit_generator.state == before


@pytest.mark.parametrize("slip", [-0.1, 1.0, "a", True])
def test_a_bad_slip_is_one_clear_error(slip: object) -> None:
    with pytest.raises(UserError, match=r"slip must be a probability in \[0, 1\)"):
        DiscreteMaze(parse_layout(LAKE), slip=slip)  # type: ignore[arg-type]


def test_only_the_discrete_maze_has_holes(tmp_path: Path) -> None:
    from startcurriculum.envs import ContinuousMaze

    with pytest.raises(UserError, match="only the discrete maze .* has holes"):
        ContinuousMaze(parse_layout(LAKE))


def test_a_frozen_lake_reaches_its_goal_from_every_start() -> None:
    for seed in range(5):
        lake = generate_maze("frozen", 12, 9, seed)
        assert lake.holes is not None and lake.holes.any() and lake.goal == (11, 0)
        assert (lake.free | lake.holes).all()  # no walls, only ice and holes
        assert parse_layout(lake.to_ascii()).free.sum() == lake.free.sum()  # all reach G


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return [{k: v for k, v in r.items() if "time" not in k} for r in csv.DictReader(handle)]


def test_a_resumed_slippery_run_draws_what_an_uninterrupted_one_would(tmp_path: Path) -> None:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.train import train

    def config(iterations: int) -> TrainConfig:
        return TrainConfig.from_dict(
            {
                "task": "maze-discrete",
                "task_options": {"layout": "gen:frozen:8x6:2", "slip": 0.3, "horizon": 30},
                "curriculum": "sg",
                "performance": "pmm",
                "iterations": iterations,
                "seed": 1,
                "trpo": {"batch_size": 300},
            }
        )

    train(config(20), tmp_path / "whole")
    train(config(10), tmp_path / "parts")
    train(config(20), tmp_path / "parts", resume=True)
    whole, parts = (
        _rows(tmp_path / "whole" / "metrics.csv"),
        _rows(tmp_path / "parts" / "metrics.csv"),
    )
    assert len(whole) == 4 and parts == whole


def test_the_gymnasium_maze_slips_the_same_way_under_the_same_seed() -> None:
    import gymnasium as gym

    import startcurriculum  # noqa: F401  (registers the ids)

    def walk(seed: int) -> list[tuple[float, ...]]:
        env = gym.make("startcurriculum/DiscreteMaze-v0", slip=0.5, layout=None)
        env.reset(seed=seed, options={"start": (2.0, 2.0)})
        return [tuple(env.step(1)[0][:2].tolist()) for _ in range(20)]

    assert walk(4) == walk(4)
    assert walk(4) != walk(5)


def test_a_lakes_map_snapshot_holds_its_holes_and_draws_them(tmp_path: Path) -> None:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.train import train
    from startcurriculum.report.maps import load_snapshot, map_snapshots, plot_maps

    config = TrainConfig.from_dict(
        {
            "task": "maze-discrete",
            "task_options": {"layout": "gen:frozen:8x6:2", "horizon": 30},
            "iterations": 5,
            "map_every": 5,
            "trpo": {"batch_size": 300},
        }
    )
    train(config, tmp_path / "run")
    snapshots = map_snapshots(tmp_path / "run")  # iteration 0's and 5's
    arrays = load_snapshot(snapshots[5])
    np.testing.assert_array_equal(arrays["holes"], generate_maze("frozen", 8, 6, 2).holes)
    assert plot_maps(tmp_path / "run", 5, tmp_path / "maps.png").stat().st_size > 0
