"""Reverse curriculum along a demonstration: the shortest-path demonstration, the window and its
moves, resume, bad settings and demonstrations, training from the command line."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from start_batches import standing_batch, walled_grid
from startcurriculum.baselines import BASELINES, DemoReverse, StartGenerator
from startcurriculum.baselines.demo_reverse import shortest_path_demo
from startcurriculum.cli import main
from startcurriculum.errors import UserError
from startcurriculum.spaces import FiniteStartSet

grid, batch = walled_grid, standing_batch


def test_is_a_start_generator_and_registered() -> None:
    assert isinstance(DemoReverse(grid()), StartGenerator)
    assert "demo-reverse" in BASELINES


@pytest.mark.parametrize("continuous", [False, True])
def test_the_shortest_path_from_the_farthest_cell_by_hand(continuous: bool) -> None:
    # (0, 0) is 4 moves from (2, 2) around the wall; each step takes the first axis that nears
    expected = [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2]]
    np.testing.assert_array_equal(shortest_path_demo(grid(continuous)), expected)


def test_a_space_without_cells_needs_a_demonstration() -> None:
    states = np.array([[0.0, 0.0], [1.0, 1.0]])
    space = FiniteStartSet(states, initial=states[1:], goal=np.array([1.0, 1.0]))
    with pytest.raises(UserError, match="has no cells to find a path through"):
        DemoReverse(space)
    DemoReverse(space, demo=np.array([[0.0, 0.0], [1.0, 1.0]]))  # its own demonstration: fine


def test_the_window_moves_back_when_success_reaches_the_threshold() -> None:
    demo = shortest_path_demo(grid())
    generator = DemoReverse(grid(), update_every=1, window=2, step=1, threshold=0.5)
    np.testing.assert_array_equal(generator.window_states(), demo[3:])
    starts = generator.sample(200, np.random.default_rng(0))
    assert {tuple(s) for s in starts} == {(2.0, 1.0), (2.0, 2.0)}
    # 1 of 3 from the window succeeded (the start (0, 0), outside it, does not count): stays
    assert generator.observe(batch([[2, 1], [2, 1], [2, 2], [0, 0]], [True, False, False, True]))
    assert generator.far == 3 and generator.stats()["demo_success"] == pytest.approx(1 / 3)
    # half succeeded: one state back
    assert generator.observe(batch([[2, 1], [2, 2]], [True, False]))
    assert generator.far == 2 and generator.stats()["demo_back"] == pytest.approx(1 / 3)
    for _ in range(5):
        generator.observe(batch(generator.window_states(), [True, True]))
    assert generator.far == 0  # at the demonstration's first state it stays
    np.testing.assert_array_equal(generator.window_states(), demo[:2])
    assert generator.stats()["demo_back"] == 1.0


def test_it_updates_every_l_iterations_over_their_episodes() -> None:
    generator = DemoReverse(grid(), update_every=2, window=1, step=2, threshold=1.0)
    assert not generator.observe(batch([[2, 2]], [True]))
    assert generator.far == 4  # not yet an update
    assert generator.observe(batch([[2, 2]], [True]))
    assert generator.far == 2 and generator.updates == 1


def test_a_resumed_generator_continues_identically() -> None:
    whole = DemoReverse(grid(True), update_every=2, window=2, step=1)
    whole.observe(batch([[2, 1]], [True]))
    whole.observe(batch([[2, 2]], [True]))
    whole.observe(batch([[2, 0]], [True]))  # half an update period pending
    resumed = DemoReverse(grid(True), update_every=2, window=2, step=1)
    resumed.load_state_dict(pickle.loads(pickle.dumps(whole.state_dict())))
    for generator in (whole, resumed):
        generator.observe(batch([[2, 1]], [True]))
    assert whole.far == resumed.far == 1 and whole.stats() == resumed.stats()
    other = DemoReverse(grid(True), demo=np.array([[2.0, 2.0]]))
    with pytest.raises(UserError, match="demonstration differs"):
        other.load_state_dict(whole.state_dict())


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"window": 0}, "window must be positive, got 0"),
        ({"step": 1.5}, "step must be an integer, got 1.5"),
        ({"threshold": 0.0}, r"threshold must be in \(0, 1\], got 0.0"),
        ({"threshold": 1.5}, r"threshold must be in \(0, 1\], got 1.5"),
    ],
)
def test_bad_settings_are_one_clear_error(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        DemoReverse(grid(), **options)


def test_bad_demonstrations_are_one_clear_error() -> None:
    with pytest.raises(UserError, match=r"an array of states \(L, 2\); got shape \(3,\)"):
        DemoReverse(grid(), demo=np.zeros(3))
    with pytest.raises(UserError, match="state 1 is not a feasible start"):
        DemoReverse(grid(), demo=np.array([[0.0, 0.0], [1.0, 1.0]]))  # (1, 1) is the wall


def test_a_users_demonstration_file_and_a_broken_one(tmp_path, capsys) -> None:
    layout = tmp_path / "maze.txt"
    layout.write_text("......\n.##...\n....#G\n")
    demo = tmp_path / "demo.npy"
    np.save(demo, np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]))
    common = ["train", "--curriculum", "demo-reverse", "--layout", str(layout),
              "--iterations", "5", "--batch-size", "200"]  # fmt: skip
    assert main([*common, "--demo-reverse-demo", str(demo), "--out", str(tmp_path / "a")]) == 0
    broken = tmp_path / "broken.npy"
    broken.write_text("not an array")
    out = tmp_path / "b"
    assert main([*common, "--demo-reverse-demo", str(broken), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot read the demonstration" in err[0]


def test_starts_recorded_in_float32_count_for_the_window() -> None:
    """The wrapper records starts from float32 observations: they still count as the
    window's states (a user's demonstration need not sit on float32 values)."""
    demo = np.array([[0.1234567891, 0.0], [1.1234567891, 0.0], [2.1234567891, 0.1]])
    generator = DemoReverse(grid(True), demo=demo, update_every=1, window=1, step=1)
    recorded = demo[2:].astype(np.float32).astype(float)
    assert not np.array_equal(recorded, demo[2:])
    generator.observe(batch(recorded, [True]))
    assert generator.far == 1 and generator.stats()["demo_success"] == 1.0
