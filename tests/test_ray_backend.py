"""Sweeps on Ray: one task per run, the same results as the local pool, failures in the log."""

from __future__ import annotations

import csv
import json
import os
import sys
from concurrent.futures import Future
from pathlib import Path
from types import SimpleNamespace

import pytest

from startcurriculum.cli import main
from startcurriculum.errors import UserError
from startcurriculum.experiments.presets import get_preset
from startcurriculum.experiments.sweep import LOG, run_sweep

LAYOUT = "......\n.##...\n....#G\n"
#: metrics that time the run, which differ between any two runs; every other column must match
TIMING = {"iteration_time", "rollout_time", "update_time", "curriculum_time", "eval_time"}


def test_without_ray_the_backend_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    from startcurriculum.experiments.ray_backend import RayExecutor

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(UserError, match=r'pip install "startcurriculum\[ray\]"'):
        RayExecutor()


class FakeRay:
    """What RayExecutor uses of the ray module, recording the calls."""

    def __init__(self, refuse: bool = False) -> None:
        self.initialized, self.refuse, self.calls = False, refuse, []

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kwargs) -> None:
        self.calls.append(("init", kwargs))
        if self.refuse:
            raise ConnectionError("Could not find any running Ray instance.\nmore detail")
        self.initialized = True

    def shutdown(self) -> None:
        self.calls.append(("shutdown", {}))
        self.initialized = False

    def remote(self, **options):
        def wrap(function):
            class Remote:
                @staticmethod
                def remote(*args, **kwargs):
                    future = Future()
                    future.set_result(function(*args, **kwargs))
                    ref = SimpleNamespace(future=lambda: future)
                    return ref

            self.calls.append(("remote", options))
            return Remote

        return wrap


def test_executor_starts_lazily_and_stops_only_what_it_started(monkeypatch) -> None:
    from startcurriculum.experiments.ray_backend import MAX_RETRIES, RayExecutor

    fake = FakeRay()
    monkeypatch.setitem(sys.modules, "ray", fake)
    with RayExecutor(num_cpus=2) as executor:
        assert fake.calls == []  # nothing started before the first job
        assert executor.submit(divmod, 7, 2).result() == (3, 1)
        assert executor.submit(pow, 2, 5).result() == 32
    assert fake.calls == [
        ("init", {"num_cpus": 2, "include_dashboard": False}),
        ("remote", {"num_cpus": 1.0, "max_retries": MAX_RETRIES}),
        ("shutdown", {}),
    ]
    # an instance already running (a test's, a notebook's) is used and left running
    fake.calls.clear()
    fake.initialized = True
    with RayExecutor(address="auto") as executor:
        executor.start()
    assert [call for call, _ in fake.calls] == ["remote"] and fake.initialized


def test_an_unreachable_cluster_is_one_line(monkeypatch) -> None:
    from startcurriculum.experiments.ray_backend import RayExecutor

    monkeypatch.setitem(sys.modules, "ray", FakeRay(refuse=True))
    with pytest.raises(
        UserError,
        match=r"cannot reach a Ray cluster at 'auto' \(Could not find any running Ray "
        r"instance.\); start one",
    ):
        RayExecutor(address="auto").start()


def test_address_without_the_ray_backend_is_refused(tmp_path: Path, capsys) -> None:
    code = main(["reproduce", "long", "--out", str(tmp_path / "s"), "--address", "auto"])
    assert code == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith("--address names a Ray cluster; it needs --backend ray")
    )
    assert not (tmp_path / "s").exists()


def _metrics(run: Path) -> list[dict[str, str]]:
    with (run / "metrics.csv").open() as file:
        rows = list(csv.DictReader(file))
    return [{k: v for k, v in row.items() if k not in TIMING and k != "wall_time"} for row in rows]


@pytest.fixture(scope="module")
def ray_instance():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False)
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_ray_sweep_equals_the_local_pool(tmp_path: Path, ray_instance) -> None:
    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    common = [
        "reproduce", "long", "--seeds", "1", "--iterations", "10", "--batch-size", "200",
        "--layout", str(layout), "--workers", "2", "--no-progress",
    ]  # fmt: skip
    assert main([*common, "--out", str(tmp_path / "ray"), "--backend", "ray"]) == 0
    assert ray_instance.is_initialized()  # the test's instance, used and left running
    assert main([*common, "--out", str(tmp_path / "local")]) == 0
    for method in ("ust", "sg-pmm"):
        ray_run, local_run = (tmp_path / b / method / "seed_0" for b in ("ray", "local"))
        assert (ray_run / "done.json").exists()
        assert _metrics(ray_run) == _metrics(local_run), method
    assert "sweep long: all 2 runs finished" in (tmp_path / "ray" / LOG).read_text()


@pytest.mark.slow
def test_a_failing_ray_task_is_logged_and_the_other_finishes(tmp_path: Path, ray_instance) -> None:
    from startcurriculum.experiments.ray_backend import RayExecutor

    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    out = tmp_path / "sweep"
    broken = out / "ust" / "seed_0"
    broken.mkdir(parents=True)
    (broken / "config.json").write_text("{not json")  # the worker's resume check fails on it
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    with (
        RayExecutor() as executor,
        pytest.raises(UserError, match=f"1 of 2 run\\(s\\) failed, first {broken}"),
    ):
        run_sweep(
            get_preset("long"), out, seeds=1, iterations=5, resume=True, executor=executor, **small
        )
    assert (out / "sg-pmm" / "seed_0" / "done.json").exists()
    log = (out / LOG).read_text()
    assert f"FAILED {broken} (UserError" in log
    # the traceback from inside the Ray worker: the trainer's resume check, the config loader
    assert "Traceback (most recent call last)" in log
    assert "experiments/train.py" in log and "is not a valid run configuration" in log


def _ray_task_pids() -> list[int]:
    """The processes of this machine that run a sweep's Ray task now (Ray titles a worker
    ``ray::_call`` while it runs :func:`~startcurriculum.experiments.ray_backend._call`),
    leaving out those of the two-node cluster that tests/test_ray_cluster.py may run beside
    this test (its nodes live under a ``sc-ray-`` temp dir)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            title = (entry / "cmdline").read_bytes().split(b"\0")[0]
            if not title.startswith(b"ray::_call"):
                continue
            status = (entry / "status").read_text()
            parent = next(int(x.split()[1]) for x in status.splitlines() if x.startswith("PPid"))
            raylet = Path(f"/proc/{parent}/cmdline").read_bytes()
        except (OSError, StopIteration):  # gone meanwhile, or not ours to read
            continue
        if b"sc-ray-" not in raylet:
            pids.append(int(entry.name))
    return pids


def _last_iteration(run: Path) -> int:
    """The iteration of the run's last complete metrics row (0 before the first)."""
    try:
        lines = (run / "metrics.csv").read_text().splitlines()[1:]
    except OSError:
        return 0
    return int(lines[-1].split(",")[0]) if lines else 0


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the Ray worker through /proc")
def test_a_killed_ray_worker_is_retried_and_resumes_from_its_checkpoint(
    tmp_path: Path, ray_instance
) -> None:
    import signal
    import threading
    import time

    from startcurriculum.experiments.ray_backend import RayExecutor

    layout = tmp_path / "maze.txt"
    layout.write_text(LAYOUT)
    small = {"task_options": {"layout": str(layout)}, "trpo": {"batch_size": 200}}
    sweep = {"seeds": 1, "iterations": 40, "only": ["sg-pmm"], **small}
    out = tmp_path / "ray"
    run = out / "sg-pmm" / "seed_0"
    failure: list[BaseException] = []

    def train_on_ray() -> None:
        try:
            with RayExecutor() as executor:
                run_sweep(get_preset("long"), out, executor=executor, **sweep)
        except BaseException as exc:  # the assertion below shows it
            failure.append(exc)

    driver = threading.Thread(target=train_on_ray)
    driver.start()
    deadline = time.monotonic() + 600
    while _last_iteration(run) < 10 and driver.is_alive() and time.monotonic() < deadline:
        time.sleep(0.02)
    killed = _ray_task_pids()
    assert killed, "no Ray task was running to kill"
    for pid in killed:
        os.kill(pid, signal.SIGKILL)
    killed_at = _last_iteration(run)
    driver.join(timeout=600)
    assert not driver.is_alive() and not failure, failure
    assert 0 < killed_at < 40, "the kill did not land mid-run"

    # the retry resumed: a second training segment, started at the checkpoint, not at 0
    segments = json.loads((run / "code.json").read_text())
    assert len(segments) == 2 and 0 < segments[1]["started_at_iteration"] < 40
    assert (run / "done.json").exists()
    assert "all 1 runs finished" in (out / LOG).read_text()

    run_sweep(get_preset("long"), tmp_path / "local", workers=1, **sweep)
    assert _metrics(run) == _metrics(tmp_path / "local" / "sg-pmm" / "seed_0")
