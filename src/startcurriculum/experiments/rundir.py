"""A run directory: config, metrics written row by row, map snapshots, atomic checkpoints.

Every file that matters survives a kill at any moment: checkpoints and snapshots are written
to a temporary file, synced and moved into place, metric rows are flushed and synced one by
one, and a resumed run first cuts ``metrics.csv`` back to the rows its checkpoint accounts
for (which also drops a half-written last line).

Damage that a kill cannot cause (a disk error, a hand edit, a copy cut short) is caught too:
a checkpoint carries the sha256 of its payload (:mod:`~startcurriculum.experiments.checkpoint`)
and the one before it is kept as ``checkpoint.prev.pt``, so a resume falls back to the newest
intact one with a one-line warning, and refuses (touching nothing) when none is intact.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.errors import UserError, warn
from startcurriculum.experiments import checkpoint as checkpoint_format
from startcurriculum.experiments.checkpoint import CheckpointError

CONFIG = "config.json"
METRICS = "metrics.csv"
CHECKPOINT = "checkpoint.pt"
#: the checkpoint before the latest, kept so that a damaged latest one costs l iterations
PREVIOUS_CHECKPOINT = "checkpoint.prev.pt"
#: where a damaged checkpoint is moved once a resume has fallen back past it
DAMAGED_CHECKPOINT = "checkpoint.damaged.pt"
DONE = "done.json"
CODE = "code.json"
MAPS = "maps"
#: where `startcurriculum evaluate` writes by default (training never does)
EVALUATION = "evaluation"
#: held (``flock``) by the one process that writes into a run or sweep directory
LOCK = ".lock"


def metrics_table(text: str) -> tuple[list[str], list[list[str]]]:
    """The header and rows of a ``metrics.csv``'s text: the one rule for what a row is, for
    resuming and for reports alike.

    The trainer appends each row as one line ending in a newline, so a line without one is a
    write cut short (a kill, a full disk), perhaps in the middle of a number, and is dropped.
    Blank lines carry nothing and are skipped. Rows of another width than the header's are
    returned as they are, for the caller to judge."""
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith(("\n", "\r")):
        lines = lines[:-1]
    table = [row for row in csv.reader(io.StringIO("".join(lines))) if row]
    if not table:
        return [], []
    return [name.strip() for name in table[0]], table[1:]


def atomic_write(path: Path, write: Callable[[Any], None], binary: bool = True) -> None:
    """Write a file through ``write(handle)`` so that readers see the old or the new file only."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _sync_directory(path.parent)


def read_arrays(path: Path, what: str, hint: str = "") -> dict[str, np.ndarray]:
    """Every array of the .npz at ``path`` (``what`` it is, for the messages); a file that
    cannot be read or is damaged is one :class:`UserError` (``hint``, if given, says what to
    do about the damage)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {name: np.asarray(data[name]) for name in data.files}
    except OSError as exc:
        raise UserError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except Exception as exc:  # zipfile, zlib and numpy each raise their own kinds
        damaged = f"{what} {path} is damaged ({type(exc).__name__}: {exc})"
        raise UserError(f"{damaged}; {hint}" if hint else damaged) from None


def _sync_directory(directory: Path) -> None:
    """Make a rename in ``directory`` durable (a no-op where directories cannot be opened)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@dataclass(frozen=True)
class LoadedCheckpoint:
    """A checkpoint found intact by :meth:`RunDirectory.load_checkpoint`."""

    state: dict[str, Any]
    path: Path
    #: one "file: what is wrong" entry for each newer checkpoint passed over
    skipped: tuple[str, ...] = ()


class RunDirectory:
    """Files of one training run under ``path``."""

    def __init__(self, path: Path | str):
        self.path = Path(path)

    # -- layout -----------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        return self.path / CONFIG

    @property
    def metrics_path(self) -> Path:
        return self.path / METRICS

    @property
    def checkpoint_path(self) -> Path:
        return self.path / CHECKPOINT

    @property
    def previous_checkpoint_path(self) -> Path:
        return self.path / PREVIOUS_CHECKPOINT

    @property
    def damaged_checkpoint_path(self) -> Path:
        return self.path / DAMAGED_CHECKPOINT

    @property
    def done_path(self) -> Path:
        return self.path / DONE

    @property
    def code_path(self) -> Path:
        return self.path / CODE

    def map_path(self, iteration: int) -> Path:
        return self.path / MAPS / f"iter_{iteration:06d}.npz"

    def holds_run(self) -> bool:
        return self.config_path.exists() or self.metrics_path.exists()

    @property
    def complete(self) -> bool:
        return self.done_path.exists()

    def create(self) -> None:
        """Create the directory, turning permission problems into one clear line."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            probe = self.path / ".write-test"
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise UserError(f"cannot write to output directory {self.path}: {reason}") from None

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the directory for this process: a second ``train`` or sweep writing into it
        at the same time (two commands given the same ``--out``) is refused in one line
        instead of interleaving checkpoints and metrics. An advisory ``flock`` on
        ``.lock``, released when the process ends however it ends; where the platform or
        the file system has no ``flock``, nothing is held."""
        try:
            import fcntl
        except ImportError:  # not POSIX
            yield
            return
        self.create()
        fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                raise UserError(
                    f"{self.path} is in use by another process (pid {holder}): wait for it "
                    "to end, or write elsewhere with another --out"
                ) from None
            except OSError:  # a file system without flock: go on unguarded
                yield
                return
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            yield
        finally:
            os.close(fd)

    def remove_leftovers(self) -> None:
        """Remove the temporary files of atomic writes that a kill cut short."""
        for leftover in self.path.glob(".*.tmp"):
            leftover.unlink(missing_ok=True)

    def clear(self) -> None:
        """Remove a previous run's files (only those a run writes)."""
        for path in (
            self.config_path,
            self.metrics_path,
            self.checkpoint_path,
            self.previous_checkpoint_path,
            self.damaged_checkpoint_path,
            self.done_path,
            self.code_path,
        ):
            path.unlink(missing_ok=True)
        self.remove_leftovers()
        maps = self.path / MAPS
        if maps.is_dir():
            for snapshot in maps.glob("*"):
                if snapshot.is_file():
                    snapshot.unlink()
        # `startcurriculum evaluate`'s outputs of the old policy, at their default place
        evaluations = self.path / EVALUATION
        if evaluations.is_dir():
            for written in evaluations.glob("iter_*_seed_*"):
                if written.is_file() and written.suffix in (".npz", ".png"):
                    written.unlink()

    # -- metrics ----------------------------------------------------------------------------
    def read_metrics(self) -> list[dict[str, str]]:
        """Complete rows of metrics.csv (:func:`metrics_table`) of the header's width."""
        if not self.metrics_path.exists():
            return []
        header, rows = metrics_table(self.metrics_path.read_text(encoding="utf-8"))
        return [dict(zip(header, row, strict=True)) for row in rows if len(row) == len(header)]

    def truncate_metrics(self, rows: int) -> None:
        """Keep the header and the first ``rows`` rows (a resume drops rows past its checkpoint)."""
        kept = self.read_metrics()[:rows]
        if not kept:
            self.metrics_path.unlink(missing_ok=True)
            return
        fields = list(kept[0].keys())

        def write(handle: Any) -> None:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n")
            writer.writeheader()
            writer.writerows(kept)

        atomic_write(self.metrics_path, write, binary=False)

    def append_metrics(self, row: Mapping[str, object]) -> None:
        """Append one row; a row with new columns (a run resumed by a newer version) first
        rewrites the file atomically with the wider header, earlier rows left blank there."""
        fields = list(row)
        if self.metrics_path.exists():
            with self.metrics_path.open(newline="") as handle:
                header = next(csv.reader(handle), [])
            if header and header != fields:
                fields = header + [f for f in row if f not in header]
                if fields != header:
                    self._rewrite_metrics(fields)
        new = not self.metrics_path.exists()
        with self.metrics_path.open("a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n", restval="")
            if new:
                writer.writeheader()
            writer.writerow({k: _format(v) for k, v in row.items()})
            handle.flush()
            os.fsync(handle.fileno())

    def _rewrite_metrics(self, fields: list[str]) -> None:
        rows = self.read_metrics()

        def write(handle: Any) -> None:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n", restval="")
            writer.writeheader()
            writer.writerows(rows)

        atomic_write(self.metrics_path, write, binary=False)

    # -- snapshots and checkpoints ----------------------------------------------------------
    def save_map(self, iteration: int, **arrays: np.ndarray) -> Path:
        path = self.map_path(iteration)
        atomic_write(
            path,
            # numpy's stub lets ``**arrays`` match its ``allow_pickle: bool`` keyword
            lambda handle: np.savez_compressed(handle, iteration=iteration, **arrays),  # type: ignore[arg-type]
        )
        return path

    def map_snapshots(self) -> dict[int, Path]:
        """The snapshot files by iteration."""
        found = {}
        directory = self.path / MAPS
        if directory.is_dir():
            for path in directory.glob("iter_*.npz"):
                digits = path.stem.removeprefix("iter_")
                if digits.isdigit():
                    found[int(digits)] = path
        return dict(sorted(found.items()))

    def check_maps(self, iteration: int) -> list[int]:
        """On resume from the checkpoint of ``iteration``: remove the snapshots past it (the
        run writes them again) and temporary files of writes cut short; return the
        iterations of the snapshots it keeps that fail their check (each array of an ``.npz``
        carries a CRC-32, verified as it is read)."""
        maps = self.path / MAPS
        if maps.is_dir():
            for leftover in maps.glob(".*.tmp"):
                leftover.unlink(missing_ok=True)
        damaged = []
        for at, path in self.map_snapshots().items():
            if at > iteration:
                path.unlink(missing_ok=True)
            elif not snapshot_intact(path):
                damaged.append(at)
        return damaged

    def save_checkpoint(self, state: Mapping[str, object]) -> None:
        """Write ``state`` as the latest checkpoint, keeping the one before as the previous.

        The new file is complete and synced before either rename, so a kill at any moment
        leaves an intact latest checkpoint, or (between the two renames) an intact previous
        one only, which :meth:`load_checkpoint` then takes.
        """
        data = checkpoint_format.dumps(state)
        self.path.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path, prefix=f".{CHECKPOINT}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
            if self.checkpoint_path.exists():
                os.replace(self.checkpoint_path, self.previous_checkpoint_path)
            os.replace(tmp, self.checkpoint_path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        _sync_directory(self.path)

    def load_checkpoint(
        self, max_rows: int | None = None, purpose: str = "resume"
    ) -> LoadedCheckpoint | None:
        """The newest intact checkpoint (latest, else previous), or None if the run has none.

        ``max_rows``: the complete rows of ``metrics.csv``; a checkpoint accounting for more
        rows than that is passed over too, since the rows it expects are gone. If there are
        checkpoints but none is usable, a :class:`UserError` names what is wrong with each (and
        what it stops: ``purpose``, a verb); nothing is changed on disk here.
        """
        skipped: list[str] = []
        for path in (self.checkpoint_path, self.previous_checkpoint_path):
            try:
                data = path.read_bytes()
            except FileNotFoundError:
                continue
            except OSError as exc:
                skipped.append(f"{path.name}: cannot be read ({exc.strerror or exc})")
                continue
            try:
                state = checkpoint_format.loads(data)
            except CheckpointError as exc:
                skipped.append(f"{path.name}: {exc}")
                continue
            rows = state.get("rows")
            if max_rows is not None and isinstance(rows, int) and rows > max_rows:
                skipped.append(
                    f"{path.name}: it accounts for {rows} metrics rows but {METRICS} holds "
                    f"only {max_rows} complete ones"
                )
                continue
            return LoadedCheckpoint(state, path, tuple(skipped))
        if skipped:
            advice = "; pass --overwrite to start the run over" if purpose == "resume" else ""
            raise UserError(
                f"cannot {purpose} {self.path}: no intact checkpoint ({'; '.join(skipped)}); "
                f"nothing was changed{advice}"
            )
        return None

    def adopt_checkpoint(self, loaded: LoadedCheckpoint) -> None:
        """After a resume fell back past damaged checkpoints: report it in one line, move the
        damaged latest aside (kept for inspection as ``checkpoint.damaged.pt``) and make the
        intact one the latest, so that the next save keeps it as the previous."""
        if not loaded.skipped:
            return
        iteration = loaded.state.get("iteration")
        warn(
            f"{self.path}: {'; '.join(loaded.skipped)}; resuming from {loaded.path.name} "
            f"(iteration {iteration}); the iterations after it are trained again"
        )
        if loaded.path != self.checkpoint_path:
            if self.checkpoint_path.exists():
                os.replace(self.checkpoint_path, self.damaged_checkpoint_path)
            os.replace(loaded.path, self.checkpoint_path)
            _sync_directory(self.path)

    def read_code_records(self) -> list[dict[str, Any]]:
        """The records of ``code.json``; an unreadable file (a hand edit) reads as none."""
        try:
            records = json.loads(self.code_path.read_text())
        except (OSError, ValueError):
            return []
        return [r for r in records if isinstance(r, dict)] if isinstance(records, list) else []

    def record_code(self, record: dict[str, Any]) -> None:
        """Append ``record`` (:func:`~startcurriculum.experiments.provenance.code_record`) to
        ``code.json``, first dropping records of invocations that started at or after its
        iteration: they produced nothing that the run still holds."""
        start = record["started_at_iteration"]
        kept = [r for r in self.read_code_records() if r.get("started_at_iteration", -1) < start]
        text = json.dumps([*kept, record], indent=2) + "\n"
        atomic_write(self.code_path, lambda handle: handle.write(text), binary=False)

    def mark_done(self, summary: Mapping[str, object]) -> None:
        text = json.dumps(summary, indent=2, sort_keys=True) + "\n"
        atomic_write(self.done_path, lambda handle: handle.write(text), binary=False)


def snapshot_intact(path: Path) -> bool:
    """Whether a map snapshot reads back whole (every array, each checked against its CRC)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            for name in data.files:
                data[name]  # noqa: B018 - reading is the check
    except Exception:  # zipfile, zlib and numpy each raise their own kinds
        return False
    return True


def _format(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    return value
