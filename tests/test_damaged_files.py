"""Damaged files: checkpoints load without unpickling code, carry a checksum, fall back to the
previous one; a damaged metrics line, config or map snapshot gets one clear line."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import pickle

import numpy as np
import pytest
import torch

from startcurriculum.cli import main
from startcurriculum.errors import UserError
from startcurriculum.experiments import checkpoint
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.experiments.train import train
from startcurriculum.rl.config import TRPOConfig

LAYOUT = "......\n.##...\n....#G\n"


def tiny_config(tmp_path, iterations=10, **fields):
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    return TrainConfig(
        task="maze-discrete",
        task_options={"layout": str(layout)},
        iterations=iterations,
        seed=1,
        map_every=5,
        trpo=TRPOConfig(batch_size=100),
        **fields,
    )


def metrics_without_timing(path):
    with path.open() as handle:
        return [
            {k: v for k, v in row.items() if not k.endswith("_time")}
            for row in csv.DictReader(handle)
        ]


# -- the format -----------------------------------------------------------------------------
def test_arrays_of_every_dtype_come_back_bit_for_bit():
    rng = np.random.default_rng(0)
    state = {
        "f8": rng.normal(size=(3, 2)),
        "f4": rng.normal(size=5).astype(np.float32)[::2],  # a non-contiguous view
        "u8": np.array([2**64 - 1, 0], dtype=np.uint64),
        "b": np.array([True, False]),
        "empty": np.zeros((0, 3)),
        "scalar": np.float64(0.1),
        "int": np.int64(-3),
        "rng": rng.bit_generator.state,
        "nested": [{"t": torch.arange(3)}, (1, "x", None)],
        "big": 2**100,
    }
    back = checkpoint.loads(checkpoint.dumps(state))
    for key in ("f8", "f4", "u8", "b", "empty"):
        assert back[key].dtype == state[key].dtype and back[key].shape == state[key].shape
        assert back[key].tobytes() == np.ascontiguousarray(state[key]).tobytes()
    assert type(back["scalar"]) is np.float64 and back["scalar"] == state["scalar"]
    assert type(back["int"]) is np.int64 and back["int"] == -3
    assert back["rng"] == state["rng"] and back["big"] == 2**100
    assert torch.equal(back["nested"][0]["t"], torch.arange(3))
    assert back["nested"][1] == (1, "x", None)


def test_a_checkpoint_payload_loads_with_weights_only():
    data = checkpoint.dumps(
        {"a": np.arange(3.0), "rng": np.random.default_rng(0).bit_generator.state}
    )
    payload = data[data.index(b"\n") + 1 :]
    torch.load(io.BytesIO(payload), weights_only=True)  # raises on any non-allowlisted global


def test_a_pickled_object_is_refused_not_run(tmp_path):
    class Boom:
        def __reduce__(self):
            return (print, ("this must never run",))

    buffer = io.BytesIO()
    torch.save({"x": Boom()}, buffer)
    with pytest.raises(checkpoint.CheckpointError, match="not a readable checkpoint"):
        checkpoint.loads(buffer.getvalue())
    # the same payload under a valid header and checksum is refused by the unpickler too
    import hashlib

    payload = buffer.getvalue()
    header = f"startcurriculum-checkpoint 1 sha256={hashlib.sha256(payload).hexdigest()} "
    data = header.encode() + f"size={len(payload)}\n".encode() + payload
    with pytest.raises(checkpoint.CheckpointError, match="does not load"):
        checkpoint.loads(data)
    with pytest.raises(TypeError):
        checkpoint.dumps({"x": np.array([object()])})
    with pytest.raises(TypeError):
        checkpoint.dumps({"x": {1, 2}})


def test_a_legacy_checkpoint_still_loads_safely():
    buffer = io.BytesIO()
    state = {"values": np.arange(4.0).reshape(2, 2), "rows": 3}
    torch.save(state, buffer)  # how checkpoints were written before the header
    back = checkpoint.loads(buffer.getvalue())
    assert np.array_equal(back["values"], state["values"]) and back["rows"] == 3


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda d: d[: len(d) // 2], "truncated"),
        (lambda d: d[:-1] + bytes([d[-1] ^ 1]), "checksum"),
        (lambda d: d[:30], "header"),
        (lambda d: b"", "not a readable checkpoint"),
        (lambda d: d.replace(b" 1 sha256", b" 9 sha256", 1), "version 9"),
        (lambda d: pickle.dumps([1, 2]), "not a readable checkpoint"),
    ],
)
def test_damage_is_detected(damage, reason):
    data = checkpoint.dumps({"a": np.arange(100.0)})
    with pytest.raises(checkpoint.CheckpointError, match=reason):
        checkpoint.loads(damage(data))


# -- a run ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A 10-iteration run (checkpoints at 5 and 10) and its files, to copy and damage."""
    base = tmp_path_factory.mktemp("reference")
    config = tiny_config(base)
    train(config, base / "run")
    return config, base / "run"


def copy_run(source, target):
    import shutil

    shutil.copytree(source, target)
    return RunDirectory(target)


def test_the_previous_checkpoint_is_kept(finished_run):
    _, path = finished_run
    run = RunDirectory(path)
    latest = run.load_checkpoint()
    assert latest.path == run.checkpoint_path and latest.state["iteration"] == 10
    previous = checkpoint.loads(run.previous_checkpoint_path.read_bytes())
    assert previous["iteration"] == 5 and previous["rows"] == 1


def test_a_damaged_latest_checkpoint_falls_back_to_the_previous(tmp_path, finished_run, capsys):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    good = run.checkpoint_path.read_bytes()
    run.checkpoint_path.write_bytes(good[: len(good) - 100])  # a copy cut short
    train(config, run.path, resume=True)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("startcurriculum: warning:")
    assert "checkpoint.pt: it is truncated" in err[0] and "iteration 5" in err[0]
    assert metrics_without_timing(run.metrics_path) == metrics_without_timing(path / "metrics.csv")
    assert run.damaged_checkpoint_path.read_bytes() == good[: len(good) - 100]
    assert checkpoint.loads(run.checkpoint_path.read_bytes())["iteration"] == 10
    assert checkpoint.loads(run.previous_checkpoint_path.read_bytes())["iteration"] == 5
    assert run.complete


def test_no_intact_checkpoint_is_refused_touching_nothing(tmp_path, finished_run):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    for target in (run.checkpoint_path, run.previous_checkpoint_path):
        data = bytearray(target.read_bytes())
        data[-10] ^= 0xFF
        target.write_bytes(bytes(data))
    before = {p: p.read_bytes() for p in run.path.rglob("*") if p.is_file()}
    with pytest.raises(UserError, match="no intact checkpoint") as error:
        train(config, run.path, resume=True)
    assert "\n" not in str(error.value) and "checksum" in str(error.value)
    assert {p: p.read_bytes() for p in run.path.rglob("*") if p.is_file()} == before


def test_a_checkpoint_ahead_of_the_metrics_is_passed_over(tmp_path, finished_run, capsys):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    lines = run.metrics_path.read_text().splitlines(keepends=True)
    run.metrics_path.write_text("".join(lines[:2]))  # the row of iteration 10 lost
    train(config, run.path, resume=True)
    assert "accounts for 2 metrics rows" in capsys.readouterr().err
    assert metrics_without_timing(run.metrics_path) == metrics_without_timing(path / "metrics.csv")


def test_a_half_written_metrics_line_is_repaired(tmp_path, finished_run):
    config = dataclasses.replace(finished_run[0], iterations=15)
    run = copy_run(finished_run[1], tmp_path / "run")
    run.done_path.unlink()
    with run.metrics_path.open("a") as handle:
        handle.write("15,1500,3")  # a kill in the middle of appending the next row
    train(config, run.path, resume=True)
    rows = metrics_without_timing(run.metrics_path)
    assert [row["iteration"] for row in rows] == ["5", "10", "15"]
    assert all(None not in row and "" not in row.values() for row in rows)


def test_a_damaged_snapshot_at_the_checkpoint_is_redrawn(tmp_path, finished_run, capsys):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    snapshot = run.map_path(10)
    original = dict(np.load(snapshot))
    data = bytearray(snapshot.read_bytes())
    data[len(data) // 2] ^= 0xFF
    snapshot.write_bytes(bytes(data))
    assert main(["maps", str(run.path), "--iteration", "10", "--out", str(tmp_path / "m.png")])
    refusal = capsys.readouterr().err.strip().splitlines()
    # the flipped byte may break the archive's structure (BadZipFile) or its deflate stream
    # (zlib.error), by where it falls; either way, one line
    assert len(refusal) == 1 and "iter_000010.npz is damaged (" in refusal[0]
    assert "a resumed run redraws the one at its checkpoint" in refusal[0]
    train(config, run.path, resume=True)
    redrawn = dict(np.load(snapshot))
    assert redrawn.keys() == original.keys()
    assert all(np.array_equal(redrawn[k], original[k]) for k in original)
    # one that cannot be redrawn (before the checkpoint) is reported and left as found
    earlier = run.map_path(5)
    earlier.write_bytes(earlier.read_bytes()[:50])
    train(config, run.path, resume=True)
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"startcurriculum: warning: {run.path}: damaged map snapshot(s) iter_000005.npz "
        "cannot be redrawn; left as found"
    ]
    assert len(earlier.read_bytes()) == 50


def test_snapshots_past_the_checkpoint_are_dropped(tmp_path, finished_run):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    run.save_map(12, performance=np.zeros((2, 2)))  # written after the last checkpoint
    (run.path / "maps" / ".iter_000013.npz.x.tmp").write_bytes(b"half")
    train(config, run.path, resume=True)
    assert sorted(run.map_snapshots()) == [0, 5, 10]
    assert not list((run.path / "maps").glob("*.tmp"))


# -- config.json ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("edit", "names"),
    [
        (lambda c: c.update(iteratons=5), ["iteratons", "valid are:", "iterations"]),
        (lambda c: c.update(iterations="many"), ["iterations", "many"]),
        (lambda c: c["trpo"].update(batch_sise=5), ["batch_sise", "valid are:", "batch_size"]),
        (lambda c: c["trpo"].update(batch_size=[1]), ["batch_size"]),
        (lambda c: c["task_options"].update(walls=1), ["walls"]),
        (lambda c: c.update(seed=True), ["seed"]),
        (lambda c: c.update(task_options=[]), ["task_options"]),
    ],
)
def test_a_bad_config_json_is_refused_touching_nothing(tmp_path, finished_run, edit, names):
    config, path = finished_run
    run = copy_run(path, tmp_path / "run")
    saved = json.loads(run.config_path.read_text())
    edit(saved)
    run.config_path.write_text(json.dumps(saved))
    before = {p: p.read_bytes() for p in run.path.rglob("*") if p.is_file()}
    with pytest.raises(UserError) as error:
        train(config, run.path, resume=True)
    message = str(error.value)
    assert "\n" not in message and "config.json" in message
    for name in names:
        assert name in message
    assert {p: p.read_bytes() for p in run.path.rglob("*") if p.is_file()} == before
