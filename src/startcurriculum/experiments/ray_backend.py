"""Sweeps on a Ray cluster: an executor with ``submit(fn, *args) -> Future`` that runs each
call as one Ray task, for :func:`~startcurriculum.experiments.sweep.run_sweep`.

A sweep's job is one training run, and a run resumes from its own directory
(``train(..., resume=True)``), so a task that Ray retries after losing its node, or a sweep
rerun with ``--resume`` after the driver stopped, continues each unfinished run from its last
checkpoint and keeps the finished ones. That needs the sweep's ``--out`` on a filesystem that
every node sees at the same path (NFS, a cluster's shared home); results are then identical to
the local process pool's for the same seeds, as a run depends only on its config and seed.

Ray is an optional extra (``pip install "startcurriculum[ray]"``) and is imported only when
this executor is built.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from types import TracebackType
from typing import Any

from startcurriculum.errors import UserError

INSTALL_HINT = 'pip install "startcurriculum[ray]"'
#: Ray retries a task whose worker or node died this many times; the retry resumes the run
#: from its checkpoint. A run that raises is not retried: its traceback goes to the sweep log.
MAX_RETRIES = 3


def import_ray() -> Any:
    """The ``ray`` module, or a :class:`UserError` that says how to install it."""
    try:
        import ray
    except ImportError:
        raise UserError(
            f"--backend ray needs Ray, which is not installed: {INSTALL_HINT}"
        ) from None
    return ray


def _call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """The body of every Ray task: ``fn`` travels by reference (module and name), so the
    workers import the same startcurriculum as the driver."""
    return fn(*args, **kwargs)


class RayExecutor:
    """Runs each ``submit(fn, *args)`` as one Ray task of ``cpus_per_run`` CPUs and returns a
    :class:`concurrent.futures.Future` of its result.

    ``address`` None starts a local Ray instance of ``num_cpus`` CPUs (all of the machine's if
    None), so at most ``num_cpus / cpus_per_run`` runs train at once; an address
    (``"auto"``, ``"ray://head:10001"``, ``"head:6379"``) joins a running cluster, whose CPUs
    set the parallelism. If Ray is already initialised in this process, it is used as is.
    Ray starts at :meth:`start` or the first ``submit``, so that a sweep refused for a user
    error (e.g. a missing ``--resume``) starts no local instance; :meth:`shutdown` stops only
    an instance this executor started.
    """

    def __init__(
        self,
        address: str | None = None,
        num_cpus: int | None = None,
        cpus_per_run: float = 1.0,
        max_retries: int = MAX_RETRIES,
    ) -> None:
        if cpus_per_run <= 0:
            raise UserError(f"cpus_per_run must be positive, got {cpus_per_run}")
        self._ray = import_ray()
        self.address = address
        self.num_cpus = num_cpus
        self.cpus_per_run = cpus_per_run
        self.max_retries = max_retries
        self._started = False
        self._remote: Any = None

    def start(self) -> None:
        """Start the local instance, or join the cluster, now (once)."""
        if self._remote is not None:
            return
        ray = self._ray
        if not ray.is_initialized():
            try:
                if self.address is None:
                    ray.init(num_cpus=self.num_cpus, include_dashboard=False)
                else:
                    ray.init(address=self.address)
            except ConnectionError as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                raise UserError(
                    f"cannot reach a Ray cluster at {self.address!r} ({first}); start one with "
                    "`ray start --head` or check --address"
                ) from None
            self._started = True
        self._remote = ray.remote(num_cpus=self.cpus_per_run, max_retries=self.max_retries)(_call)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        self.start()
        return self._remote.remote(fn, *args, **kwargs).future()

    def shutdown(self) -> None:
        """Stop the local Ray instance if this executor started it."""
        if self._started:
            self._ray.shutdown()
            self._started = False
        self._remote = None

    def __enter__(self) -> RayExecutor:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.shutdown()
