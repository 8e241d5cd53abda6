"""`startcurriculum evaluate`: a trained run's policy from every evaluation start, by cell and
by distance from the goal, with the run directory left as it was."""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import numpy as np
import pytest

import chain_task  # registers "chain"
from startcurriculum.experiments.config import TrainConfig, TRPOConfig
from startcurriculum.experiments.evaluate import StartEvaluation, evaluate_run, grid_distances
from startcurriculum.experiments.train import train


def test_grid_distances_follow_free_paths_around_walls():
    free = np.array(
        [
            [1, 1, 1, 1],
            [0, 0, 0, 1],
            [1, 1, 1, 1],
            [1, 0, 0, 0],
        ],
        dtype=bool,
    )
    distance = grid_distances(free, (0, 0))
    # the wall row forces the path round by column 3
    assert distance[0].tolist() == [0, 1, 2, 3]
    assert distance[1].tolist() == [-1, -1, -1, 4]
    assert distance[2].tolist() == [8, 7, 6, 5]
    assert distance[3].tolist() == [9, -1, -1, -1]
    # a free cell walled off is unreachable, in any dimension
    cube = np.ones((3, 3, 3), dtype=bool)
    cube[1, 1, :] = False
    cube[2, 2, 2] = True
    cube[1, 2, 2] = cube[2, 1, 2] = cube[2, 2, 1] = False
    distance = grid_distances(cube, (0, 0, 0))
    assert distance[2, 2, 2] == -1 and distance[0, 0, 2] == 2 and distance[2, 2, 0] == 4
    assert (distance[~cube] == -1).all()


def test_success_by_distance_bands():
    evaluation = StartEvaluation(
        iteration=7,
        starts=np.zeros((8, 1)),
        success=np.array([1, 1, 1, 1, 1, 0, 0, 0], dtype=bool),
        lengths=np.ones(8, dtype=np.int64),
        distance=np.array([0, 1, 2, 3, 4, 5, 6, -1]),
        distance_unit="cells",
    )
    bands = evaluation.by_distance(bands=2)
    # the unreachable episode is left out; 7 episodes split at the median distance, 3
    assert bands == [(0.0, 3.0, 3, 1.0), (3.0, 6.0, 4, 0.5)]
    assert evaluation.success_rate == pytest.approx(5 / 8)
    single = StartEvaluation(
        iteration=0,
        starts=np.zeros((2, 1)),
        success=np.array([True, False]),
        lengths=np.ones(2, dtype=np.int64),
        distance=np.array([3.0, 3.0]),
        distance_unit="state",
    )
    assert single.by_distance() == [(3.0, 3.0, 2, 0.5)]


@pytest.fixture(scope="module")
def chain_run(tmp_path_factory) -> Path:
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
    out = tmp_path_factory.mktemp("evaluate") / "run"
    train(config, out)
    return out


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(path.relative_to(directory)): path.read_bytes()
        for path in sorted(directory.rglob("*"))
        if path.is_file()
    }


def test_every_free_cell_is_evaluated_and_the_run_is_left_alone(chain_run):
    before = _snapshot(chain_run)
    evaluation = evaluate_run(chain_run, rollouts=40, seed=3)
    assert _snapshot(chain_run) == before
    assert evaluation.iteration == 40 and evaluation.distance_unit == "cells"
    # every free cell (1..11) 40 times, each at its shortest-path distance from cell 11
    cells = np.round(evaluation.starts[:, 0]).astype(int)
    assert np.bincount(cells, minlength=12).tolist() == [0] + [40] * 11
    assert (evaluation.distance == 11 - cells).all()
    for cell in range(1, 12):
        rate = evaluation.success[cells == cell].mean()
        assert evaluation.cell_success[cell] == pytest.approx(rate)
    assert np.isnan(evaluation.cell_success[0])  # the pit is no start
    # the checkpoint's policy, not a fresh one: it agrees with the run's last evaluation
    with open(chain_run / "metrics.csv", newline="") as handle:
        final = float(list(csv.DictReader(handle))[-1]["success_rate"])
    assert abs(evaluation.success_rate - final) < 0.2, (evaluation.success_rate, final)
    # the same arguments draw the same episodes
    again = evaluate_run(chain_run, rollouts=40, seed=3)
    assert (again.success == evaluation.success).all()
    assert (again.lengths == evaluation.lengths).all()


def test_a_space_without_cells_is_binned_by_distance_in_the_state(tmp_path):
    pytest.importorskip("torch")
    config = TrainConfig(
        task="chain",
        imports=["chain_task"],
        task_options={"length": 8, "horizon": 12, "finite": True},
        curriculum="ust",
        performance="pmn",
        iterations=5,
        seed=0,
        trpo=TRPOConfig(batch_size=200),
    )
    train(config, tmp_path / "run")
    evaluation = evaluate_run(tmp_path / "run", rollouts=3)
    assert evaluation.distance_unit == "state" and evaluation.cell_success is None
    assert evaluation.success.size == 7 * 3  # the finite set's 7 evaluation states
    # the chain's finite set names no goal state, so its first initial state (6) stands in
    assert np.allclose(evaluation.distance, np.abs(evaluation.starts[:, 0] - 6.0))
    saved = np.load(evaluation.save(tmp_path / "out" / "e.npz"))
    assert (saved["success"] == evaluation.success).all() and str(saved["distance_unit"]) == "state"


def test_a_finite_set_is_evaluated_on_trainings_own_subset(tmp_path):
    from startcurriculum.experiments.components import make_env
    from startcurriculum.experiments.train import evaluation_starts

    config = TrainConfig(
        task="chain",
        imports=["chain_task"],
        # 10 of the 39 states, a subset drawn from the run's seed
        task_options={"length": 40, "horizon": 12, "finite": True, "evaluation_size": 10},
        curriculum="ust",
        performance="pmn",
        iterations=5,
        eval_rollouts=1,
        seed=4,
        trpo=TRPOConfig(batch_size=200),
    )
    training = evaluation_starts(config, make_env(config).start_space, iteration=5)
    train(config, tmp_path / "run")
    evaluation = evaluate_run(tmp_path / "run", rollouts=2, seed=9)
    assert training.shape == (10, 1)
    assert np.array_equal(evaluation.starts, np.repeat(training, 2, axis=0))
    # its outputs at their default place go with the run when it is trained over
    from startcurriculum.experiments.rundir import EVALUATION

    written = evaluation.save(tmp_path / "run" / EVALUATION / "iter_000005_seed_9.npz")
    kept = tmp_path / "run" / EVALUATION / "notes.txt"
    kept.write_text("the user's own file\n")
    train(config, tmp_path / "run", overwrite=True)
    assert not written.exists() and kept.exists()


def test_a_damaged_latest_checkpoint_is_said_and_the_previous_evaluated(chain_run, tmp_path, capfd):
    import shutil

    run = tmp_path / "copy"
    shutil.copytree(chain_run, run)
    (run / "checkpoint.pt").write_bytes(b"not a checkpoint")
    evaluation = evaluate_run(run, rollouts=1)
    assert evaluation.iteration == 35  # checkpoint.prev.pt, one evaluation earlier
    warning = capfd.readouterr().err
    assert "checkpoint.pt" in warning and "evaluating checkpoint.prev.pt (iteration 35)" in warning
    assert (run / "checkpoint.pt").read_bytes() == b"not a checkpoint"  # left as found
    (run / "checkpoint.prev.pt").write_bytes(b"nor this")
    result = _cli("evaluate", str(run))
    _one_line_error(result, "cannot evaluate")
    assert "--overwrite" not in result.stderr


def _cli(*args: str) -> subprocess.CompletedProcess:
    return chain_task.run_cli(*args)


def test_the_command_writes_outcomes_and_a_picture(chain_run, tmp_path):
    result = _cli("evaluate", str(chain_run), "--rollouts", "4", "--out", str(tmp_path / "e"))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("iteration 40: success ")
    assert "over 44 new episodes, 4 from each of 11 starts (a fresh evaluation" in lines[0]
    assert "cells from the goal" in lines[1]
    written = [Path(line) for line in lines[-2:]]
    assert [p.name for p in written] == [
        "iter_000040_seed_0_rollouts_4.npz",
        "iter_000040_seed_0_rollouts_4.png",
    ]
    assert all(p.is_file() and p.stat().st_size > 0 for p in written)
    # the saved outcomes read back whole, and redraw the picture without a rollout
    from startcurriculum.experiments.evaluate import load_evaluation

    saved = load_evaluation(written[0])
    assert saved.iteration == 40 and saved.success.size == 44 and saved.per_start == 4
    assert saved.cell_origin is not None and saved.cell_origin.tolist() == [0.0]  # a 1-D chain
    written[1].unlink()
    again = _cli("evaluate", str(chain_run), "--redraw", str(written[0]))
    assert again.returncode == 0, again.stderr
    assert Path(again.stdout.strip()) == written[1] and written[1].stat().st_size > 0
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04broken")
    _one_line_error(
        _cli("evaluate", str(chain_run), "--redraw", str(tmp_path / "bad.npz")), "damaged"
    )


def _one_line_error(result: subprocess.CompletedProcess, fragment: str) -> None:
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def test_a_directory_without_a_trained_run_is_one_line(tmp_path):
    _one_line_error(_cli("evaluate", str(tmp_path)), "is not a run directory")
    (tmp_path / "config.json").write_text('{"task": "maze-discrete"}')
    _one_line_error(_cli("evaluate", str(tmp_path)), "has no checkpoint")
    _one_line_error(_cli("evaluate", str(tmp_path), "--rollouts", "0"), "--rollouts")


def test_an_output_path_that_is_a_file_is_one_line(chain_run, tmp_path):
    (tmp_path / "taken").write_text("a file, not a directory\n")
    result = _cli("evaluate", str(chain_run), "--rollouts", "1", "--out", str(tmp_path / "taken"))
    _one_line_error(result, "cannot write to")


def test_start_groups_are_reported_apart_and_saved(tmp_path):
    """A task's start groups (the key insertion's in the lock, above it): each group's
    episodes and success, NaN for an empty one, and their masks in the saved file."""
    from startcurriculum.experiments.evaluate import StartEvaluation

    evaluation = StartEvaluation(
        iteration=4,
        starts=np.zeros((4, 2)),
        success=np.array([True, False, True, True]),
        lengths=np.ones(4, dtype=np.int64),
        distance=np.zeros(4),
        distance_unit="state",
        groups={
            "in_lock": np.array([True, True, False, False]),
            "above_lock": np.array([False, False, True, True]),
            "nowhere": np.zeros(4, dtype=bool),
        },
    )
    found = evaluation.group_success()
    assert found["in_lock"] == (2, 0.5) and found["above_lock"] == (2, 1.0)
    assert found["nowhere"][0] == 0 and np.isnan(found["nowhere"][1])
    with np.load(evaluation.save(tmp_path / "e.npz")) as saved:
        np.testing.assert_array_equal(saved["group_in_lock"], [True, True, False, False])
