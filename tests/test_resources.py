"""Resources: a full disk or a read-only output directory is one clear line, and the files
already written stay intact, so the run continues with --resume once there is room."""

from __future__ import annotations

import csv
import errno
import os

import pytest

from startcurriculum.cli import main
from startcurriculum.errors import UserError
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.experiments.train import train
from startcurriculum.rl.config import TRPOConfig

LAYOUT = "......\n.##...\n....#G\n"


def tiny_config(directory):
    layout = directory / "maze.txt"
    layout.write_text(LAYOUT)
    return TrainConfig(
        task_options={"layout": str(layout)},
        iterations=15,
        seed=2,
        map_every=5,
        trpo=TRPOConfig(batch_size=100),
    )


def rows(path):
    with path.open() as handle:
        return [
            {k: v for k, v in r.items() if not k.endswith("_time")} for r in csv.DictReader(handle)
        ]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    base = tmp_path_factory.mktemp("reference")
    config = tiny_config(base)
    train(config, base / "run")
    return config, rows(base / "run" / "metrics.csv")


@pytest.mark.parametrize("failing_sync", [2, 5, 8, 12])
def test_a_full_disk_is_one_line_and_the_run_resumes(
    tmp_path, monkeypatch, reference, failing_sync
):
    config, expected = reference
    real_fsync, calls = os.fsync, []

    def fsync(fd):
        calls.append(fd)
        if len(calls) >= failing_sync:  # the disk is full from the n-th durable write on
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    out = tmp_path / "run"
    with pytest.raises(UserError) as error:
        train(config, out, resume=True)
    message = str(error.value)
    assert "\n" not in message and "No space left on device" in message and "--resume" in message
    monkeypatch.setattr(os, "fsync", real_fsync)

    run = RunDirectory(out)
    assert not list(out.rglob(".*.tmp"))  # no temporary file left behind
    if run.checkpoint_path.exists():
        run.load_checkpoint()  # what is there is intact
    train(config, out, resume=True)
    assert rows(run.metrics_path) == expected


def test_a_full_disk_through_the_cli_is_one_line(tmp_path, monkeypatch, capsys):
    tiny_config(tmp_path)
    real_fsync, calls = os.fsync, []

    def fsync(fd):
        calls.append(fd)
        if len(calls) >= 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    args = ["train", "--layout", str(tmp_path / "maze.txt"), "--iterations", "10", "--batch-size",
            "100", "--out", str(tmp_path / "run"), "--no-progress"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("startcurriculum train: error: cannot write")


def test_a_read_only_output_directory_is_one_line(tmp_path, reference):
    config, _ = reference
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        probe = locked / "probe"
        try:
            probe.write_text("")
        except PermissionError:
            pass
        else:
            probe.unlink()
            pytest.skip("permissions do not stop this user (root): chmod cannot make it read-only")
        with pytest.raises(UserError, match="cannot write to output directory") as error:
            train(config, locked / "run")
        assert "\n" not in str(error.value)
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o755)


def test_a_run_writes_only_inside_its_directory(tmp_path, monkeypatch):
    """Nothing in a config names a file to write: the layout is read, the run directory is
    --out, and every file in it has a fixed name (so a config cannot aim writes elsewhere)."""
    inputs, work = tmp_path / "inputs", tmp_path / "cwd"
    inputs.mkdir()
    work.mkdir()
    monkeypatch.chdir(work)
    config = tiny_config(inputs)
    config.iterations = 10
    train(config, tmp_path / "out" / "run")
    assert [p.name for p in inputs.iterdir()] == ["maze.txt"] and not list(work.iterdir())
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["run"]
    written = {
        p.relative_to(tmp_path / "out" / "run").as_posix()
        for p in (tmp_path / "out" / "run").rglob("*")
    }
    assert written == {
        "config.json", "code.json", "metrics.csv", "checkpoint.pt", "checkpoint.prev.pt",
        "done.json", "maps", "maps/iter_000000.npz", "maps/iter_000005.npz", "maps/iter_000010.npz",
        ".lock",  # held while the run trains (one writer per directory)
    }  # fmt: skip


@pytest.mark.parametrize("layout", ["/dev/zero", "FIFO", "DIR", "BIG"])
def test_a_layout_option_reads_only_a_regular_file_of_layout_size(tmp_path, layout):
    from startcurriculum.envs.layout import MAX_LAYOUT_BYTES, load_layout

    if layout == "FIFO":
        os.mkfifo(tmp_path / "fifo")  # reading it would block forever
        layout = str(tmp_path / "fifo")
    elif layout == "DIR":
        layout = str(tmp_path)
    elif layout == "BIG":
        (tmp_path / "big.txt").write_text("." * (MAX_LAYOUT_BYTES + 1))
        layout = str(tmp_path / "big.txt")
    with pytest.raises(UserError, match="not a regular file|at most"):
        load_layout(layout)
