"""A run killed with SIGKILL at any moment resumes with no row lost or duplicated and every
non-timing value identical to an uninterrupted run with the same seed."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

LAYOUT = "........\n.##..#..\n...#...G\n"
ITERATIONS = 40


def command(
    layout: Path, out: Path, curriculum: str, performance: str, task: str, *extra: str
) -> list[str]:
    return [
        sys.executable, "-m", "startcurriculum.cli", "train", "--task", task,
        "--layout", str(layout),
        "--curriculum", curriculum, "--performance", performance,
        "--iterations", str(ITERATIONS), "--batch-size", "400", "--seed", "3",
        "--out", str(out), "--no-progress", *extra,
    ]  # fmt: skip


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return [{k: v for k, v in row.items() if "time" not in k} for row in csv.DictReader(handle)]


def row_count(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def kill_after_rows(cmd: list[str], metrics: Path, at_least: int) -> bool:
    """Start cmd, SIGKILL it once metrics.csv has ``at_least`` rows; False if it finished."""
    process = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if process.poll() is not None:
            return False
        if row_count(metrics) >= at_least:
            time.sleep(0.05)  # land somewhere inside the next iterations
            process.send_signal(signal.SIGKILL)
            process.wait()
            return True
        time.sleep(0.01)
    process.kill()
    raise AssertionError("training made no progress")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("task", "curriculum", "performance"),
    [
        ("maze-discrete", "sg", "pmm"),
        ("maze-discrete", "tpg", "truth"),
        ("maze-continuous", "sg", "pmn"),
        ("maze-continuous", "rc", "pmm"),
        ("maze-discrete", "asp", "pmm"),
    ],
)
def test_sigkill_then_resume_matches_uninterrupted(tmp_path, task, curriculum, performance):
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    reference = tmp_path / "reference"
    done = subprocess.run(
        command(layout, reference, curriculum, performance, task), capture_output=True
    )
    assert done.returncode == 0, done.stderr

    run = tmp_path / "killed"
    metrics = run / "metrics.csv"
    assert kill_after_rows(command(layout, run, curriculum, performance, task), metrics, 2)
    killed_rows = row_count(metrics)
    assert 2 <= killed_rows < ITERATIONS // 5
    resume = command(layout, run, curriculum, performance, task, "--resume")
    kill_after_rows(resume, metrics, killed_rows + 2)
    final = subprocess.run(resume, capture_output=True)
    assert final.returncode == 0, final.stderr

    expected, got = rows(reference / "metrics.csv"), rows(metrics)
    assert [r["iteration"] for r in got] == [str(i) for i in range(5, ITERATIONS + 1, 5)]
    assert got == expected

    # code.json: the first start and every resume that kept something, in order.
    records = json.loads((run / "code.json").read_text())
    starts = [r["started_at_iteration"] for r in records]
    assert starts[0] == 0 and len(starts) >= 2
    assert starts == sorted(set(starts)) and starts[-1] < ITERATIONS
    assert all(s % 5 == 0 for s in starts)  # resumes start at checkpoints
    assert len({(r["commit"], r["torch"]) for r in records}) == 1


def test_metrics_rows_with_new_columns_keep_the_file_aligned(tmp_path):
    from startcurriculum.experiments.rundir import RunDirectory

    run = RunDirectory(tmp_path)
    run.append_metrics({"iteration": 5, "success_rate": 0.5})
    run.append_metrics({"iteration": 10, "success_rate": 0.6, "walk_steps": 7})
    run.append_metrics({"success_rate": 0.7, "iteration": 15})
    assert (tmp_path / "metrics.csv").read_text().splitlines() == [
        "iteration,success_rate,walk_steps",
        "5,0.5,",
        "10,0.6,7",
        "15,0.7,",
    ]


def test_evaluating_every_other_update_trains_the_same_run(tmp_path):
    """``eval_every`` thins the rows (evaluations, checkpoints), not the training: the rows it
    keeps equal the every-update run's, a resume from its checkpoint included."""
    pytest.importorskip("torch")
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.train import train
    from startcurriculum.rl.config import TRPOConfig

    def run(out: Path, iterations: int, every: int, resume: bool = False) -> list[dict[str, str]]:
        config = TrainConfig(
            iterations=iterations, eval_every=every, trpo=TRPOConfig(batch_size=300)
        )
        train(config, out, resume=resume)
        return [
            {k: v for k, v in r.items() if not k.endswith("_time")}
            for r in rows(out / "metrics.csv")
        ]

    every = run(tmp_path / "every", 22, 1)
    thin = run(tmp_path / "thin", 22, 2)
    assert [r["iteration"] for r in every] == ["5", "10", "15", "20", "22"]
    assert [r["iteration"] for r in thin] == ["10", "20", "22"]
    keep = ("iteration", "env_steps", "success_rate", "start_support", "pm_mean")
    for row in thin:
        (same,) = [r for r in every if r["iteration"] == row["iteration"]]
        assert {k: row[k] for k in keep} == {k: same[k] for k in keep}
    # a thin run stopped at 20 and extended to 22 from its checkpoint ends the same
    run(tmp_path / "short", 20, 2)
    extended = run(tmp_path / "short", 22, 2, resume=True)
    assert {k: extended[-1][k] for k in keep} == {k: thin[-1][k] for k in keep}
    with pytest.raises(Exception, match="eval_every must be a positive integer"):
        TrainConfig(eval_every=0).validate()
