"""PMM, ground-truth and visited maps against small cases counted by hand."""

from __future__ import annotations

import numpy as np
import pytest

from startcurriculum.performance import GroundTruthMap, PerformanceMap, VisitedMap
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch


def space3x2(continuous=False) -> GridStartSpace:
    free = np.ones((3, 2), bool)
    free[1, 1] = False
    return GridStartSpace(free=free, goal=(2, 0), continuous=continuous)


def batch(episodes: list[list[tuple[float, float]]], success: list[bool]) -> TrajectoryBatch:
    states = np.array([s for ep in episodes for s in ep], dtype=float)
    episode = np.concatenate([np.full(len(ep), i) for i, ep in enumerate(episodes)])
    return TrajectoryBatch(
        states=states,
        episode=episode,
        success=np.array(success),
        lengths=np.array([len(ep) for ep in episodes]),
        starts=np.array([ep[0] for ep in episodes], dtype=float),
    )


def test_pmm_counts_every_state_by_hand():
    pmm = PerformanceMap(space3x2())
    # episode 0 (success): (0,0) (1,0) (1,0) ; episode 1 (failure): (0,0) (0,1)
    pmm.observe(batch([[(0, 0), (1, 0), (1, 0)], [(0, 0), (0, 1)]], [True, False]))
    assert not pmm.values.any()  # nothing until refit
    pmm.refit()
    expected = np.zeros((3, 2))
    expected[0, 0] = 1 / 2  # one successful visit of two
    expected[1, 0] = 2 / 2
    expected[0, 1] = 0 / 1
    np.testing.assert_allclose(pmm.values, expected)
    np.testing.assert_allclose(pmm.predict(np.array([[1.2, -0.3], [0, 1], [7, 7]])), [1, 0, 0])


def test_pmm_accumulates_until_refit_then_forgets():
    pmm = PerformanceMap(space3x2())
    pmm.observe(batch([[(0, 0)]], [True]))
    pmm.observe(batch([[(0, 0)], [(0, 0)], [(2, 1)]], [False, False, True]))
    pmm.refit()
    assert pmm.values[0, 0] == 1 / 3 and pmm.values[2, 1] == 1.0
    pmm.observe(batch([[(2, 1)]], [False]))
    pmm.refit()  # rebuilt from the new data only
    assert pmm.values[0, 0] == 0 and pmm.values[2, 1] == 0


def test_pmm_continuous_cells_and_outside_states():
    pmm = PerformanceMap(space3x2(continuous=True))
    pmm.observe(batch([[(0.4, 0.2), (0.6, -0.4), (-0.7, 0.0)]], [True]))
    pmm.refit()
    assert pmm.values[0, 0] == 1.0 and pmm.values[1, 0] == 1.0
    assert pmm.values.sum() == 2.0  # (-0.7, 0) lies outside the grid and is dropped


def test_pmm_state_dict_roundtrip():
    pmm = PerformanceMap(space3x2())
    pmm.observe(batch([[(0, 0)]], [True]))
    other = PerformanceMap(space3x2())
    other.load_state_dict(pmm.state_dict())
    other.refit()
    assert other.values[0, 0] == 1.0


def test_ground_truth_rolls_out_every_free_cell():
    space = space3x2()
    seen = []

    def rollout(starts):
        seen.append(starts.copy())
        # success exactly from cells with x >= 1, each episode one state long
        return batch([[tuple(s)] for s in starts], list(starts[:, 0] >= 1))

    truth = GroundTruthMap(space, rollout, rollouts_per_cell=3)
    truth.refit()
    starts = seen[0]
    assert starts.shape == (5 * 3, 2)
    assert not np.any((starts[:, 0] == 1) & (starts[:, 1] == 1))  # never the wall
    assert truth.extra_steps == 15
    expected = np.zeros((3, 2))
    expected[1, 0] = expected[2, 0] = expected[2, 1] = 1.0
    np.testing.assert_allclose(truth.values, expected)


def test_visited_map_masks_truth_with_pmm():
    space = space3x2()

    def rollout(starts):
        return batch([[tuple(s)] for s in starts], [True] * len(starts))

    visited = VisitedMap(GroundTruthMap(space, rollout, rollouts_per_cell=1))
    visited.refit()  # before training: only the goal survives
    expected = np.zeros((3, 2))
    expected[2, 0] = 1.0
    np.testing.assert_allclose(visited.values, expected)
    # (0,0) visited successfully, (0,1) only by a failure → zero
    visited.observe(batch([[(0, 0)], [(0, 1)]], [True, False]))
    visited.refit()
    expected = np.zeros((3, 2))
    expected[0, 0] = 1.0
    np.testing.assert_allclose(visited.values, expected)


def test_pmm_goal_value_pins_the_goal_cell():
    pmm = PerformanceMap(space3x2(), goal_value=1.0)
    pmm.observe(batch([[(1, 0)]], [True]))
    pmm.refit()
    assert pmm.values[2, 0] == 1.0 and pmm.values[1, 0] == 1.0
    assert PerformanceMap(space3x2()).values[2, 0] == 0.0


def test_pmm_unvisited_keep_holds_a_cell_until_a_trajectory_crosses_it_again():
    pmm = PerformanceMap(space3x2(), unvisited="keep")
    pmm.observe(batch([[(0, 0), (1, 0)], [(0, 1)]], [True, False]))
    pmm.refit()
    assert pmm.values[0, 0] == 1.0 and pmm.values[1, 0] == 1.0 and pmm.values[0, 1] == 0.0
    pmm.observe(batch([[(1, 0)], [(0, 1)]], [False, True]))
    pmm.refit()
    # (0, 0) was not crossed: kept at 1; the two crossed cells read the new data only
    assert pmm.values[0, 0] == 1.0 and pmm.values[1, 0] == 0.0 and pmm.values[0, 1] == 1.0
    assert pmm.values[2, 1] == 0.0  # never visited: 0 as under the paper's rule
    # the same data under the paper's rule forgets (0, 0)
    zero = PerformanceMap(space3x2())
    zero.observe(batch([[(0, 0), (1, 0)]], [True]))
    zero.refit()
    zero.observe(batch([[(1, 0)]], [True]))
    zero.refit()
    assert zero.values[0, 0] == 0.0 and zero.values[1, 0] == 1.0


def test_pmm_unvisited_keep_survives_a_checkpoint_and_bad_values_are_refused():
    pmm = PerformanceMap(space3x2(), unvisited="keep")
    pmm.observe(batch([[(0, 0)]], [True]))
    pmm.refit()
    other = PerformanceMap(space3x2(), unvisited="keep")
    other.load_state_dict(pmm.state_dict())
    other.observe(batch([[(2, 1)]], [False]))
    other.refit()
    assert other.values[0, 0] == 1.0 and other.values[2, 1] == 0.0
    with pytest.raises(ValueError, match="unvisited must be one of"):
        PerformanceMap(space3x2(), unvisited="forget")


def test_config_refuses_an_unknown_pmm_unvisited_rule_in_one_line():
    from startcurriculum.errors import UserError
    from startcurriculum.experiments.config import TrainConfig

    keep = TrainConfig(performance_options={"unvisited": "keep"}).validate()
    assert keep.performance_options == {"goal_value": None, "unvisited": "keep"}
    message = r"^performance model 'pmm': unvisited must be one of zero, keep, got 'x'$"
    with pytest.raises(UserError, match=message):
        TrainConfig(performance_options={"unvisited": "x"}).validate()
    old = TrainConfig.from_dict({"pmm_unvisited": "keep", "tpg_temperature": 0.5}).validate()
    assert old.performance_options["unvisited"] == "keep"  # an old config's flat key
    assert old.selector_options == {"half_one_sided": True, "delta": 1.0}  # SG's, not TPG's


def test_a_run_builds_its_pmm_with_the_configured_unvisited_rule(tmp_path):
    pytest.importorskip("torch")
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.rundir import RunDirectory
    from startcurriculum.experiments.train import Trainer

    for rule in ("zero", "keep"):
        config = TrainConfig(
            task="chain",
            imports=["chain_task"],
            task_options={"length": 12, "horizon": 20},
            performance_options={"unvisited": rule},
        )
        trainer = Trainer(config, RunDirectory(tmp_path / rule))
        assert isinstance(trainer.performance, PerformanceMap)
        assert trainer.performance.unvisited == rule
