"""A sweep on a two-node Ray cluster started on this machine (a head and a second node that
share ``--out``): its runs train on both nodes and equal the local pool's, row for row."""

from __future__ import annotations

import contextlib
import csv
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from startcurriculum.cli import main

pytest.importorskip("ray")

LAYOUT = "......\n.##...\n....#G\n"
BIN = Path(sys.executable).parent
#: the columns that time a run: the only ones two runs of one seed may differ in
TIMING = {"iteration_time", "rollout_time", "update_time", "curriculum_time", "eval_time"}


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _start_node(temp_dir: str, *where: str) -> subprocess.Popen:
    """``ray start ... --block`` in the background: a SIGTERM to it stops that node's processes."""
    command = [
        str(BIN / "ray"), "start", *where, "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
        "--temp-dir", temp_dir, "--disable-usage-stats", "--block",
    ]  # fmt: skip
    return subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


def _alive_nodes(address: str) -> int:
    probe = (
        f"import ray; ray.init(address={address!r}, logging_level='ERROR');"
        "print(sum(node['Alive'] for node in ray.nodes()))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=False
    )
    lines = done.stdout.strip().splitlines()
    return int(lines[-1]) if done.returncode == 0 and lines and lines[-1].isdigit() else 0


@pytest.fixture
def two_nodes() -> Iterator[tuple[str, str]]:
    """A head and a second node of one CPU each; yields (address, temp dir)."""
    # a short root: Ray's Unix sockets live under it, and a socket path has a length limit
    temp_dir = tempfile.mkdtemp(prefix="sc-ray-", dir="/tmp")
    address = f"127.0.0.1:{_free_port()}"
    nodes = [_start_node(temp_dir, "--head", "--port", address.split(":")[1],
                         "--include-dashboard", "false")]  # fmt: skip
    try:
        deadline = time.monotonic() + 300
        while _alive_nodes(address) < 1:
            assert time.monotonic() < deadline, "the Ray head did not start"
            time.sleep(1.0)
        nodes.append(_start_node(temp_dir, "--address", address))
        while _alive_nodes(address) < 2:
            assert time.monotonic() < deadline, "the second Ray node did not join"
            time.sleep(1.0)
        yield address, temp_dir
    finally:
        for node in reversed(nodes):
            node.send_signal(signal.SIGTERM)
            with contextlib.suppress(subprocess.TimeoutExpired):
                node.wait(timeout=120)
            if node.poll() is None:
                node.kill()
        shutil.rmtree(temp_dir, ignore_errors=True)


def _task_nodes(temp_dir: str) -> set[int]:
    """The raylets (one per node) of this cluster whose workers run a sweep's task now."""
    raylets = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if not (entry / "cmdline").read_bytes().startswith(b"ray::_call"):
                continue
            status = (entry / "status").read_text()
            parent = next(int(x.split()[1]) for x in status.splitlines() if x.startswith("PPid"))
            raylet = Path(f"/proc/{parent}/cmdline").read_bytes()
        except (OSError, StopIteration):
            continue
        if b"raylet" in raylet and temp_dir.encode() in raylet:
            raylets.add(parent)
    return raylets


def _metrics(run: Path) -> list[dict[str, str]]:
    with (run / "metrics.csv").open() as file:
        rows = list(csv.DictReader(file))
    return [{k: v for k, v in row.items() if k not in TIMING and k != "wall_time"} for row in rows]


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the Ray workers through /proc")
def test_a_sweep_on_two_nodes_equals_the_local_pool(tmp_path: Path, two_nodes) -> None:
    address, temp_dir = two_nodes
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    common = [
        "reproduce", "long", "--seeds", "1", "--iterations", "30", "--batch-size", "200",
        "--layout", str(layout), "--workers", "2", "--no-progress",
    ]  # fmt: skip
    # the driver is its own process, as a user's would be: this one keeps no Ray state
    sweep = subprocess.Popen(
        [str(BIN / "startcurriculum"), *common, "--out", str(tmp_path / "ray"),
         "--backend", "ray", "--address", address],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    seen: set[int] = set()
    while sweep.poll() is None:
        seen |= _task_nodes(temp_dir)
        time.sleep(0.05)
    output = sweep.stdout.read() if sweep.stdout else ""
    assert sweep.returncode == 0, output
    # one CPU per node and one per run: the two runs trained side by side, one on each node
    assert len(seen) == 2, f"the runs' workers sat under {len(seen)} raylet(s)"

    assert main([*common, "--out", str(tmp_path / "local")]) == 0
    for method in ("ust", "sg-pmm"):
        ray_run, local_run = (tmp_path / b / method / "seed_0" for b in ("ray", "local"))
        assert (ray_run / "done.json").exists()
        assert _metrics(ray_run) == _metrics(local_run), method
